/* src/io/spool.h — what the streamed writers share (not public): an unnamed scratch file
 * beside the output, and a copy of one file's bytes into another (docs/io.md "Memory",
 * the writers). */
#ifndef GB_IO_SPOOL_H
#define GB_IO_SPOOL_H

#include <stdint.h>
#include <stdio.h>
#include <sys/types.h>

/* An unnamed file in path's folder (O_TMPFILE; else one created and unlinked at once),
 * open for reading and writing: nothing is left behind, whatever happens. NULL with
 * errno set when the folder takes none. */
FILE *gb_io_unnamed_beside(const char *path);

/* Bytes [0, len) of fd `from` appended at fd `to`'s position (copy_file_range where the
 * kernel can, else 1 MiB at a time); *crc, when not NULL, continued over them. GB_OK or
 * GB_EIO naming `path`. */
int gb_io_copy_fd(int from, int to, off_t len, const char *path, uint32_t *crc);

#endif

/* A spool: one unnamed scratch file beside the output holding several streams' bytes
 * in the order they come, each stream's pieces remembered (offset, length; adjacent
 * pieces merged), so that a format that lays channels out one after another can take
 * them as they are made and copy each stream whole at the end. */
typedef struct gb_io_spool gb_io_spool;
gb_io_spool *gb_io_spool_create(const char *path, size_t n_streams);   /* NULL: errno/message */
int gb_io_spool_write(gb_io_spool *s, size_t i, const void *p, size_t n);
/* Stream i's bytes appended at fd `to` (crc continued when not NULL). */
int gb_io_spool_copy(gb_io_spool *s, size_t i, int to, uint32_t *crc);
void gb_io_spool_destroy(gb_io_spool *s);   /* NULL: no-op */
