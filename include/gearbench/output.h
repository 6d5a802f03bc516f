/* gearbench/output.h — writing output files safely, and JSON helpers shared by the
 * library's writers and the CLI. Every output is written to a temporary file beside
 * the target and renamed into place on success, so a failed run never leaves a
 * half-written file nor clobbers an existing one. */
#ifndef GEARBENCH_OUTPUT_H
#define GEARBENCH_OUTPUT_H

#include "gearbench/api.h"

#include <stdio.h>
#include <stddef.h>
#include <jansson.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gb_atomic_file gb_atomic_file;

/* Open "<dir>/.<name>.tmp.PID.XXXXXX" for writing (first removing such files of this
 * user whose process is gone: a killed run's leftovers). The file gets the mode of the file it
 * replaces, or 0666 less the process's umask. NULL and GB_ECANTCREAT when the folder
 * does not exist or is not writable, or when `path` names anything but a regular file
 * (a symbolic link, FIFO, device, socket or folder is never replaced). */
GB_API gb_atomic_file *gb_atomic_open(const char *path);
/* The stream to write to (owned by the handle). */
GB_API FILE *gb_atomic_stream(gb_atomic_file *f);
/* The temporary file's path, for libraries that open files by name (HDF5). */
GB_API const char *gb_atomic_temp_path(const gb_atomic_file *f);
/* Flush, fsync, close, check for write errors (GB_EIO), check that the target is still
 * a regular file or absent (GB_ECANTCREAT), rename into place and fsync the folder
 * (GB_EIO if that fails: the new file is in place but may not survive a crash). The
 * temporary file is removed on every failure before the rename. The handle is freed
 * whatever the outcome. */
GB_API int gb_atomic_commit(gb_atomic_file *f);
/* Close and delete the temporary file; NULL is a no-op. */
GB_API void gb_atomic_abort(gb_atomic_file *f);

/* A JSON array of the values; NaN/Inf become null. NULL when out of memory. */
GB_API json_t *gb_json_doubles(const double *x, size_t n);
/* Write `doc` (indented, keys in insertion order, 17 significant digits) atomically. */
GB_API int gb_json_write_file(const json_t *doc, const char *path);

/* Create a directory and its parents (like mkdir -p); GB_ECANTCREAT on failure. */
GB_API int gb_mkdir_p(const char *path);

#ifdef __cplusplus
}
#endif
#endif
