/* src/io/hdf5_pieces.h — the pieces of our HDF5 writer (recording_hdf5.c) that the MAT
 * v7.3 writer (mat73_writer.c) shares: property lists and the HDF5 error text. Not
 * installed. Call them under gb_io_hdf5_lock (recording_internal.h). */
#ifndef GB_IO_HDF5_PIECES_H
#define GB_IO_HDF5_PIECES_H

#include <hdf5.h>
#include <stddef.h>

/* A new fapl (H5Pclose it) with libver bounds [low, high] and strong close, or -1. */
hid_t gb_io_hdf5_fapl_bounds(H5F_libver_t low, H5F_libver_t high);
/* A new fcpl: no object times (the same recording makes the same bytes), a user block
 * of `userblock` bytes (0: none; else a power of 2, >= 512). -1 on failure. */
hid_t gb_io_hdf5_fcpl_userblock(hsize_t userblock);
/* A new dcpl: no object times; rank > 0: chunks of chunk[rank], shuffle + deflate
 * `level` when level > 0, then Fletcher-32 (last: it covers the bytes as stored).
 * rank 0: no chunks, no filters. -1 on failure. */
hid_t gb_io_hdf5_dcpl_chunks(int rank, const hsize_t *chunk, int level);
/* The innermost message on HDF5's error stack into buf ("" when none); *write_failed
 * (may be NULL): 1 when some entry is a refused write (an I/O error). Returns buf. */
const char *gb_io_hdf5_last_error(char *buf, size_t n, int *write_failed);

#endif
