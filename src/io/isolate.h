/* src/io/isolate.h — a driver's open, checked first in a child process (not public).
 * HDF5 1.10 and libmatio trust a file's structure: a flipped bit can crash them,
 * allocate gigabytes or loop for ever (found by our fuzzers, reproduced without
 * gearbench). For a driver marked `isolate`, gb_io_open asks a child process to open
 * the file exactly as the driver will (and to read its metadata and touch what the
 * driver's check op names), under a time and a memory limit; only a file the child
 * opened whole is then opened in the process. */
#ifndef GB_IO_ISOLATE_H
#define GB_IO_ISOLATE_H

#include "driver.h"

/* GB_OK: the child opened `path` with `d` and `opt`'s channel selection; else the
 * child's own failure (its code and message), or GB_EDATA naming the file when the
 * child crashed or overran ("HDF5 could not read 'x': it is corrupt (...)"). Thread-
 * safe (requests are serialised). */
int gb_io_isolated_open(const gb_io_driver *d, const char *path, const gb_read_options *opt);

/* 1 in the child that checks the opens, 0 in the process: work that cannot crash or
 * hang and that the process repeats anyway (a large file's checksum, whose read could
 * pass the child's time limit) can be left to the process. */
int gb_io_isolated_child(void);
void gb_io_set_isolated_child(void);   /* the child, after the fork (isolate_state.c) */

#endif
