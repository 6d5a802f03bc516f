/* src/io/driver.h — one driver per recording file format (not public), as libsndfile's
 * and GDAL's drivers are: a probe that recognises the format by its content, an open
 * that checks the layout and lists the channels, a read of any range of samples, the
 * metadata, a close, and (where the ecosystem writes the format) a writer.
 * gb_recording_read, gb_recording_detect, gb_recording_write and the chain's recording
 * stream know formats only through the table in src/io/driver_table.c: detection is the
 * drivers' probes in turn, and a file no probe claims is refused naming what was tried.
 *
 * Writing a driver: fill a gb_io_driver (static const), add it to driver_table.c in its
 * probe order, and give its open a struct that starts with a gb_io_reader. */
#ifndef GB_IO_DRIVER_H
#define GB_IO_DRIVER_H

#include "gearbench/recording.h"

#include <stddef.h>
#include <sys/types.h>

/* What a probe sees: the file's first bytes (up to GB_IO_PROBE_BYTES, fewer for a
 * smaller file), its size, its path (for a probe that must look further in). */
enum { GB_IO_PROBE_BYTES = 4096 };
typedef struct gb_io_probe {
    const char *path;
    off_t size;                 /* > 0 */
    const unsigned char *head;  /* [n] */
    size_t n;
} gb_io_probe;

typedef struct gb_io_reader gb_io_reader;

/* The operations of an open file. Every `i` is < reader->n (the caller checks). */
typedef struct gb_io_reader_ops {
    /* Free everything; reader not NULL. */
    void (*close)(gb_io_reader *r);
    /* out[len] = samples [o, o + len) of channel i, o + len <= its length, len > 0, in
     * engineering units (any scale the format carries applied). Any range; cheapest
     * when successive calls on one channel move forward. Needed only for channels
     * whose info data is NULL. GB_EDATA / GB_EIO naming the file and channel. */
    int (*read)(gb_io_reader *r, size_t i, size_t o, double *out, size_t len);
    /* Optional (NULL: read(0, length) into a gb_big_alloc buffer): channel i whole, in
     * a new buffer the caller frees (NULL for an empty channel). */
    int (*load)(gb_io_reader *r, size_t i, double **data);
    /* Optional (NULL: none): add the file's metadata (numbers and strings) to rec. */
    int (*meta)(gb_io_reader *r, gb_recording *rec);
    /* Optional: a driver that read the whole file into a recording at open hands it
     * over (gb_io_memory_reader); the reader is then empty and only closed. */
    gb_recording *(*take)(gb_io_reader *r);
    /* Optional, for isolated drivers: touch every structure a later read walks (HDF5:
     * each chunk's index entry), so that the isolated open meets a corrupt one first. */
    int (*check)(gb_io_reader *r);
} gb_io_reader_ops;

/* The start of every driver's open-file struct. */
struct gb_io_reader {
    const gb_io_reader_ops *ops;
    size_t n;            /* channels: only the selected ones (opt->channels), in file order */
    gb_channel *ch;      /* [n], owned by the driver: name, unit, rate, ppr, length; data
                            the whole channel when the driver holds it in memory (then
                            read may be NULL), else NULL */
};

typedef struct gb_io_driver {
    const char *name;          /* gb_format_name of `format` */
    gb_format format;
    const char *what;          /* what it reads, for "tried: ..." (e.g. "NI TDMS") */
    /* 1 when the content is this format (never fails; reads nothing past p->head
     * unless it must). */
    int (*probe)(const gb_io_probe *p);
    /* Open a file the probe claimed (or that the caller's opt->format names): check
     * the layout, keep only the selected channels (an absent requested name fails
     * through gb_io_selection_missing), apply opt->rate_hz where the file carries no
     * rate. NULL after gb_error_set: GB_ENOINPUT (not this format after all), GB_EDATA
     * (malformed, truncated, no rate and no opt->rate_hz), GB_ENOTFOUND, GB_ENOMEM,
     * GB_EINVAL (an option this format cannot take). */
    gb_io_reader *(*open)(const char *path, off_t size, const gb_read_options *opt);
    /* Optional (NULL: read only): write every channel and the metadata. The generic
     * layer has checked rec and path; the driver writes through a temporary name and
     * a rename (gb_atomic_* in output.h), so a failure leaves no partial file. */
    int (*write)(const gb_recording *rec, const char *path, const gb_write_options *opt);
    /* Lower-case file name endings that select this writer for GB_FORMAT_AUTO
     * (".mat"), NULL-terminated; NULL for none. HDF5 takes every other name. */
    const char *const *extensions;
    /* 1: the library behind the driver trusts the file's structure (HDF5, libmatio):
     * gb_io_open runs open (+ meta + check) in a child process first (isolate.h) */
    int isolate;
} gb_io_driver;

/* The drivers in probe order, NULL-terminated (src/io/driver_table.c). */
extern const gb_io_driver *const gb_io_drivers[];
extern const gb_io_driver gb_io_driver_hdf5;     /* recording_hdf5.c */
extern const gb_io_driver gb_io_driver_mat;      /* recording_mat.c */
extern const gb_io_driver gb_io_driver_tdms;     /* recording_tdms.c */
extern const gb_io_driver gb_io_driver_uff58;    /* recording_uff58.c */
extern const gb_io_driver gb_io_driver_csv;      /* recording_csv.c */
extern const gb_io_driver gb_io_driver_sndfile;  /* recording_sndfile.c */

/* The driver of a format, or NULL for GB_FORMAT_AUTO / an unknown value. */
const gb_io_driver *gb_io_driver_of(gb_format format);
/* The writer a file name ending selects for GB_FORMAT_AUTO (a driver's `extensions`);
 * HDF5 for every other name. path not NULL. */
const gb_io_driver *gb_io_writer_for(const char *path);

/* Open a recording file: the GB_ENOINPUT checks every reader shares (exists, regular,
 * readable, non-empty), opt's selection (GB_EINVAL), the format (opt's, else the first
 * probe that claims the content; none: GB_ENOINPUT listing every driver's `what`), then
 * the driver's open. opt may be NULL. *driver (may be NULL) receives the driver. */
gb_io_reader *gb_io_open(const char *path, const gb_read_options *opt, const gb_io_driver **driver);
/* close(NULL) is a no-op. */
void gb_io_close(gb_io_reader *r);
/* Channel i whole into a new buffer (the driver's load, else read; a copy of the info's
 * data when it is in memory); NULL with GB_OK for an empty channel. */
int gb_io_load(gb_io_reader *r, size_t i, double **data);
/* out[len] = samples [o, o + len) of channel i, whatever the driver holds. */
int gb_io_read_range(gb_io_reader *r, size_t i, size_t o, double *out, size_t len);

/* Add r's metadata to rec: the driver's meta, or a memory reader's recording's. */
int gb_io_meta(gb_io_reader *r, gb_recording *rec);

/* ---- helpers the drivers share (src/io/reader.c; they call no driver) ---- */

/* A reader over a recording already read whole (taken over, freed with the reader):
 * for formats that are cheapest read in one pass (CSV, audio). NULL (rec freed) when
 * out of memory; NULL rec gives NULL. */
gb_io_reader *gb_io_memory_reader(gb_recording *rec);

/* opt->units overrides ("CH=UNIT") for channel `name`, or NULL. */
const char *gb_io_unit_override(const gb_read_options *opt, const char *name);
/* The rate to use for a channel whose file carries none: opt->rate_hz when > 0
 * (GB_OK), else GB_EDATA naming the file and channel and the option (--rate HZ). */
int gb_io_rate_required(const gb_read_options *opt, const char *path, const char *name,
                        double *rate);

#endif
