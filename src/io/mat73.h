/* src/io/mat73.h — the MAT v7.3 files gearbench writes (mat73_writer.c; docs/io.md
 * "MAT files"): how the reader (recording_mat.c) knows one and checks it whole. Not
 * installed. */
#ifndef GB_IO_MAT73_H
#define GB_IO_MAT73_H

#include <stddef.h>
#include <sys/types.h>

/* The start of the header text of every v7.3 file gearbench writes. */
#define GB_IO_MAT73_PREFIX "MATLAB 7.3 MAT-file, Platform: gearbench"

/* 1 when the file's first n bytes (head) are our v7.3 header. */
int gb_io_mat73_ours(const unsigned char *head, size_t n);

/* Our v7.3 file at path (size bytes) checked through: every object header (checksums),
 * every compact variable's bytes, every channel's chunk index (all its chunks, each at
 * its boundary, inside the file; the chunks' own Fletcher-32 is checked as they are
 * read). GB_OK, or GB_EDATA naming the file and the variable. *variables (may be NULL):
 * the number of objects seen (top level and inside structs). Takes the HDF5 lock: call
 * it unlocked. */
int gb_io_mat73_verify(const char *path, off_t size, size_t *variables);

#endif
