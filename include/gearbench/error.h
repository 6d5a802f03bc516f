/* gearbench/error.h — one error enum for the whole library, its messages, and the
 * sysexits code each maps to. Every fallible function returns an int from this enum
 * (GB_OK = 0, errors negative); constructors return NULL. Either way the failing call
 * records a one-line, human-readable message (thread-local) that gb_error_message()
 * returns: "cannot open 'x.h5': No such file or directory". The library never prints. */
#ifndef GEARBENCH_ERROR_H
#define GEARBENCH_ERROR_H

#include "gearbench/api.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum gb_status {
    GB_OK = 0,
    GB_ENOMEM = -1,      /* allocation failed or size overflow */
    GB_EINVAL = -2,      /* bad argument or option value (caller's mistake) */
    GB_EDATA = -3,       /* input data is malformed or unusable (NaN, no pulses, ...) */
    GB_ENOINPUT = -4,    /* an input file cannot be opened or is not a known format */
    GB_ECANTCREAT = -5,  /* an output file cannot be created */
    GB_EIO = -6,         /* read or write failed part way */
    GB_ECONFIG = -7,     /* parameter/campaign file or --set is wrong */
    GB_ENOTFOUND = -8,   /* a named channel/key/test does not exist */
    GB_ESOLVER = -9,     /* the integrator or an eigen-solver failed */
    GB_EUNSTABLE = -10,  /* the requested fixed step is unstable for the system */
    GB_ECHECK = -11,     /* a validation ran but failed its tolerances */
    GB_ENOTIMPL = -12,   /* the requested feature is not built yet */
    GB_EBUSY = -13,      /* another writer holds the output's lock: try again later */
    GB_ECANCELLED = -14  /* a progress callback or an observer asked the run to stop */
} gb_status;

/* Short fixed text for a code ("out of memory"); never NULL, also for unknown codes. */
GB_API const char *gb_strerror(int code);

/* The sysexits.h code for a library code: EINVAL/ENOTFOUND 64, EDATA/ESOLVER 65,
 * ENOINPUT 66, ECANTCREAT 73, EIO 74, ECONFIG/EUNSTABLE 78, ECHECK 1, ENOMEM 71,
 * ENOTIMPL 69, EBUSY 75 (EX_TEMPFAIL), ECANCELLED 130 (as a shell reports an
 * interrupted command: 128 + SIGINT), GB_OK 0. */
GB_API int gb_exit_code(int code);

/* Record `code` with a printf-style message for this thread and return `code`, so
 * that `return gb_error_set(GB_EDATA, "channel '%s' has NaN at %zu", name, i);`
 * works. Messages longer than 1023 bytes are truncated. An argument may be
 * gb_error_message() itself: `gb_error_set(c, "reading '%s': %s", p, gb_error_message())`. */
GB_API int gb_error_set(int code, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Prefix the current message with context: "reading 'a.h5': " + old message.
 * Returns the current code. */
GB_API int gb_error_prefix(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* The last message and code recorded on this thread ("" and GB_OK if none). */
GB_API const char *gb_error_message(void);
GB_API int gb_error_code(void);
GB_API void gb_error_clear(void);

#ifdef __cplusplus
}
#endif
#endif
