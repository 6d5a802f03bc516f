/* Error codes, their messages and sysexits mapping; the thread-local last message. */
#include "gearbench/error.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

enum { MSG_MAX = 1024 };
static _Thread_local char last_msg[MSG_MAX];
static _Thread_local int last_code;

const char *gb_strerror(int code)
{
    switch (code) {
    case GB_OK: return "success";
    case GB_ENOMEM: return "out of memory";
    case GB_EINVAL: return "invalid argument";
    case GB_EDATA: return "bad input data";
    case GB_ENOINPUT: return "cannot open input";
    case GB_ECANTCREAT: return "cannot create output";
    case GB_EIO: return "input/output error";
    case GB_ECONFIG: return "bad configuration";
    case GB_ENOTFOUND: return "not found";
    case GB_ESOLVER: return "solver failed";
    case GB_EUNSTABLE: return "unstable step";
    case GB_ECHECK: return "validation check failed";
    case GB_ENOTIMPL: return "not implemented";
    case GB_EBUSY: return "output busy";
    case GB_ECANCELLED: return "cancelled";
    default: return "unknown error";
    }
}

int gb_exit_code(int code)
{
    switch (code) {
    case GB_OK: return 0;
    case GB_EINVAL: case GB_ENOTFOUND: return 64;   /* EX_USAGE */
    case GB_EDATA: case GB_ESOLVER: return 65;       /* EX_DATAERR */
    case GB_ENOINPUT: return 66;                     /* EX_NOINPUT */
    case GB_ENOTIMPL: return 69;                     /* EX_UNAVAILABLE */
    case GB_ENOMEM: return 71;                       /* EX_OSERR */
    case GB_ECANTCREAT: return 73;                   /* EX_CANTCREAT */
    case GB_EIO: return 74;                          /* EX_IOERR */
    case GB_ECONFIG: case GB_EUNSTABLE: return 78;   /* EX_CONFIG */
    case GB_EBUSY: return 75;                        /* EX_TEMPFAIL */
    case GB_ECANCELLED: return 130;                  /* 128 + SIGINT */
    case GB_ECHECK: return 1;
    default: return 70;                              /* EX_SOFTWARE */
    }
}

int gb_error_set(int code, const char *fmt, ...)
{
    /* formatted into a buffer of its own first: an argument may be gb_error_message()
     * itself (a message wrapped in a new one), which vsnprintf must not write over */
    char msg[MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    memcpy(last_msg, msg, sizeof last_msg);
    last_code = code;
    return code;
}

int gb_error_prefix(const char *fmt, ...)
{
    char prefix[MSG_MAX], old[MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(prefix, sizeof prefix, fmt, ap);
    va_end(ap);
    memcpy(old, last_msg, sizeof old);
    size_t plen = strlen(prefix);
    memcpy(last_msg, prefix, plen);
    size_t room = sizeof last_msg - plen - 1;
    size_t olen = strnlen(old, room);
    memcpy(last_msg + plen, old, olen);
    last_msg[plen + olen] = '\0';
    return last_code;
}

const char *gb_error_message(void)
{
    if (last_msg[0] == '\0' && last_code != GB_OK)
        return gb_strerror(last_code);
    return last_msg;
}

int gb_error_code(void) { return last_code; }

void gb_error_clear(void)
{
    last_msg[0] = '\0';
    last_code = GB_OK;
}
