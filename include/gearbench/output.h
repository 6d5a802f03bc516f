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

/* A JSON string of the text s: s itself when it is UTF-8, else s with every byte that is
 * not part of a well-formed UTF-8 sequence read as Latin-1 (a channel name or path written
 * in another encoding: jansson takes UTF-8 only); json null for s NULL. NULL when out of
 * memory (docs/io.md "Text encodings"). */
GB_API json_t *gb_json_text(const char *s);
/* json_object_set_new with the key read as gb_json_text reads text (a key that is a
 * channel name or a metadata key of a file in another encoding): 0, or -1 with v
 * released. */
GB_API int gb_json_set(json_t *obj, const char *key, json_t *v);
/* A JSON array of the values; NaN/Inf become null. NULL when out of memory. */
GB_API json_t *gb_json_doubles(const double *x, size_t n);
/* Write `doc` (indented, keys in insertion order, 17 significant digits) atomically. */
GB_API int gb_json_write_file(const json_t *doc, const char *path);

/* Create a directory and its parents (like mkdir -p); GB_ECANTCREAT on failure. */
GB_API int gb_mkdir_p(const char *path);

/* ---- an output folder written in one piece (src/io/outdir.c) ----------------------- */
typedef struct gb_output_dir gb_output_dir;

/* Lock DIR (flock on ".DIR.lock" beside it: GB_EBUSY at once when another writer holds
 * it), remove the leftovers of killed runs into DIR, and create the temporary folder
 * "DIR.tmp.XXXXXX" beside DIR. DIR may exist: it must be a folder, or a link of ours to
 * a version folder ".DIR.v.XXXXXX" (the fallback below); a file, FIFO, device, socket or
 * a symbolic link elsewhere is refused with GB_ECANTCREAT, as is a parent that cannot
 * be created or written. Fails early, before any work is done. The lock is held until
 * commit or abort. docs/robustness.md, "Outputs and faults", has the whole protocol. */
GB_API gb_output_dir *gb_output_dir_begin(const char *dir);
/* The temporary folder to write into (owned by the handle). */
GB_API const char *gb_output_dir_temp(const gb_output_dir *d);
/* Publish the outputs in one step: entries of the old DIR that this run did not write
 * (the user's files, an earlier run's) are hard-linked (or copied) into the temporary
 * folder, everything is fsync'ed, and then the temporary folder is renamed to DIR (DIR
 * absent) or swapped with it by renameat2(RENAME_EXCHANGE) and the old set removed.
 * Without RENAME_EXCHANGE (EINVAL/ENOSYS, or GEARBENCH_NO_RENAME_EXCHANGE=1) the
 * folder becomes the version ".DIR.v.XXXXXX" and a symbolic link DIR to it is renamed
 * over DIR (with no links either: DIR moved aside, then the new folder renamed to DIR).
 * A reader sees the old set or the new one, never a mix. The handle is freed and the
 * lock released. On failure before the rename: GB_ECANTCREAT (GB_EIO for a failed
 * write or fsync, GB_ENOMEM), DIR as it was and the temporary folder removed; a failed
 * fsync of the parent after the rename is GB_EIO with the new set in place. */
GB_API int gb_output_dir_commit(gb_output_dir *d);
/* Remove the temporary folder and its files, release the lock; NULL is a no-op. */
GB_API void gb_output_dir_abort(gb_output_dir *d);
/* Remove the temporary folders of every output folder begun and not yet committed, and
 * the temporary file of every gb_atomic_file not yet committed or aborted. Only system
 * calls: safe in a SIGINT/SIGTERM handler (the CLI's). */
GB_API void gb_output_dir_cleanup_signal(void);

#ifdef __cplusplus
}
#endif
#endif
