/* Audio-style recordings (docs/io.md): anything libsndfile reads (WAV, RF64, W64,
 * FLAC, ...). Channels are named by `--names a,b,c`, else by the sidecar NAME.channels
 * (one line per channel: `name [unit [scale [ppr]]]`, `#` comments), else ch0, ch1...
 * The interleaved frames are read block-wise into a small buffer and de-interleaved
 * straight into each selected channel's double buffer. */
#include "gearbench/recording.h"
#include "gearbench/error.h"
#include "recording_internal.h"
#include "driver.h"
#include "gearbench/output.h"
#include "common/big_alloc.h"
#include "checksum.h"
#include "spool.h"

#include <ctype.h>
#include <errno.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <fcntl.h>
#include <unistd.h>
#include <sndfile.h>

/* A block of 16 Ki samples whatever the channel count: 128 KiB of doubles, 64 KiB of
 * floats, so that the block and the lines it spreads into stay in the cache. */
enum { BLOCK_SAMPLES = 16384 };
/* libsndfile's own limit. */
enum { MAX_CHANNELS = 1024 };

typedef struct chan_desc {
    char *name;
    char *unit;
    double scale;
    int ppr;
} chan_desc;

static void descs_free(chan_desc *d, size_t n)
{
    for (size_t i = 0; d != NULL && i < n; i++) {
        free(d[i].name);
        free(d[i].unit);
    }
    free(d);
}

static int names_unique(const chan_desc *d, size_t n, size_t *dup)
{
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < i; j++)
            if (strcmp(d[i].name, d[j].name) == 0) {
                *dup = i;
                return 0;
            }
    return 1;
}

/* --names "a,b,c": exactly one per channel, no empties or duplicates (GB_EINVAL:
 * the caller's option is wrong, not the file). */
static int descs_from_names(const char *names, const char *path, int channels, chan_desc *d)
{
    const char *p = names;
    size_t count = 1;
    for (const char *q = names; *q; q++)
        count += *q == ',';
    if (count != (size_t)channels)
        return gb_error_set(GB_EINVAL, "%zu channel name%s given for '%s', which has %d channel%s",
                            count, count == 1 ? "" : "s", path, channels, channels == 1 ? "" : "s");
    for (int i = 0; i < channels; i++) {
        const char *comma = strchr(p, ',');
        size_t len = comma ? (size_t)(comma - p) : strlen(p);
        while (len > 0 && isspace((unsigned char)*p)) { p++; len--; }
        while (len > 0 && isspace((unsigned char)p[len - 1])) len--;
        if (len == 0)
            return gb_error_set(GB_EINVAL, "empty channel name in '%s'", names);
        d[i].name = strndup(p, len);
        d[i].unit = strdup("");
        d[i].scale = 1.0;
        if (d[i].name == NULL || d[i].unit == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        p = comma ? comma + 1 : p + len;
    }
    size_t dup;
    if (!names_unique(d, (size_t)channels, &dup))
        return gb_error_set(GB_EINVAL, "channel name '%s' given twice in '%s'", d[dup].name, names);
    return GB_OK;
}

/* Open for reading without blocking on a FIFO (O_NONBLOCK; the check of the type
 * comes after). */
static FILE *open_nonblocking(const char *name)
{
    int fd = open(name, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
        return NULL;
    FILE *fp = fdopen(fd, "r");
    if (fp == NULL)
        close(fd);
    return fp;
}

/* "run.wav.channels" first, then "run.channels". */
static FILE *open_sidecar(const char *path, char *sidecar, size_t size)
{
    snprintf(sidecar, size, "%s.channels", path);
    FILE *fp = open_nonblocking(sidecar);
    if (fp != NULL)
        return fp;
    const char *slash = strrchr(path, '/');
    const char *dot = strrchr(path, '.');
    if (dot == NULL || (slash != NULL && dot < slash) || dot == path || dot[-1] == '/')
        return NULL;
    snprintf(sidecar, size, "%.*s.channels", (int)(dot - path), path);
    return open_nonblocking(sidecar);
}

static int parse_sidecar_line(char *line, const char *sidecar, size_t lineno, chan_desc *d)
{
    /* fields are words separated by blanks; a word with blanks inside is written in
     * double quotes ("N m"), which are not part of it (docs/io.md) */
    char *fields[5] = { NULL };
    int nf = 0;
    char *p = line;
    for (;;) {
        while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n')
            p++;
        if (*p == '\0' || nf == 5)
            break;
        char *start = p;
        if (*p == '"') {
            start = ++p;
            while (*p != '\0' && *p != '"')
                p++;
            if (*p != '"')
                return gb_error_set(GB_EDATA, "sidecar '%s' line %zu: a quote '\"' that is not "
                                    "closed", sidecar, lineno);
        } else {
            while (*p != '\0' && *p != ' ' && *p != '\t' && *p != '\r' && *p != '\n')
                p++;
        }
        if (*p != '\0')
            *p++ = '\0';
        fields[nf++] = start;
    }
    if (nf == 0)
        return gb_error_set(GB_EDATA, "sidecar '%s' line %zu: empty", sidecar, lineno);
    if (nf > 4)
        return gb_error_set(GB_EDATA, "sidecar '%s' line %zu: more than 4 fields "
                            "(expected 'name unit scale [ppr]')", sidecar, lineno);
    if (fields[0][0] == '\0')
        return gb_error_set(GB_EDATA, "sidecar '%s' line %zu: an empty channel name (\"\")", sidecar,
                            lineno);
    d->scale = 1.0;
    d->ppr = 0;
    d->name = strdup(fields[0]);
    d->unit = strdup(nf >= 2 && strcmp(fields[1], "-") != 0 ? fields[1] : "");
    if (d->name == NULL || d->unit == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    if (nf >= 3) {
        char *end;
        errno = 0;
        d->scale = strtod(fields[2], &end);
        if (*end != '\0' || errno != 0 || !isfinite(d->scale) || d->scale == 0.0)
            return gb_error_set(GB_EDATA, "sidecar '%s' line %zu: scale '%s' is not a finite, "
                                "non-zero number", sidecar, lineno, fields[2]);
    }
    if (nf == 4) {
        char *end;
        errno = 0;
        long v = strtol(fields[3], &end, 10);
        if (*end != '\0' || errno != 0 || v < 0 || v > INT_MAX)
            return gb_error_set(GB_EDATA, "sidecar '%s' line %zu: ppr '%s' is not an integer >= 0",
                                sidecar, lineno, fields[3]);
        d->ppr = (int)v;
    }
    return GB_OK;
}

/* The first line of the sidecars gearbench writes since their checksum line (docs/io.md
 * "Checksums"): it says the last line is the checksum, so a sidecar cut before it is
 * refused. Older sidecars said "(written by gearbench with 'x.wav')" only, and those
 * without a checksum line read as before. */
#define SIDECAR_SUM_HEAD "# name unit scale ppr (written by gearbench with '"
#define SIDECAR_SUM_TAIL "'; its last line is its checksum)\n"

static int says_checksum_follows(const char *line, size_t len)
{
    const size_t h = sizeof SIDECAR_SUM_HEAD - 1, t = sizeof SIDECAR_SUM_TAIL - 1;
    return len >= h + t && strncmp(line, SIDECAR_SUM_HEAD, h) == 0 && strcmp(line + len - t, SIDECAR_SUM_TAIL) == 0;
}

/* The audio file against the checksum line of its sidecar: its size, then the CRC-32 of
 * every byte, read in pieces (one pass over the file, nothing held). */
static int verify_audio(const char *path, const char *sidecar, long long bytes, uint32_t sum)
{
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return gb_error_set(GB_EIO, "cannot read '%s': %s", path, strerror(errno));
    struct stat st;
    int rc = GB_OK;
    if (fstat(fd, &st) != 0)
        rc = gb_error_set(GB_EIO, "cannot read '%s': %s", path, strerror(errno));
    else if ((long long)st.st_size < bytes)
        rc = gb_error_set(GB_EDATA, "'%s' is truncated: %lld bytes, its sidecar '%s' says gearbench "
                          "wrote %lld (a copy or a write that did not finish)", path,
                          (long long)st.st_size, sidecar, bytes);
    else if ((long long)st.st_size > bytes)
        rc = gb_error_set(GB_EDATA, "'%s' is corrupt or was edited: %lld bytes, its sidecar '%s' "
                          "says gearbench wrote %lld (remove the sidecar's checksum line to read it "
                          "as it is)", path, (long long)st.st_size, sidecar, bytes);
    uint32_t crc = 0;
    if (rc == GB_OK)
        rc = gb_io_crc32_fd(fd, (off_t)bytes, path, &crc);
    close(fd);
    if (rc == GB_OK && crc != sum)
        rc = gb_error_set(GB_EDATA, "'%s': checksum mismatch: the file is corrupt (its CRC-32 is "
                          "%08" PRIx32 ", its sidecar '%s' says gearbench wrote %08" PRIx32 ")",
                          path, crc, sidecar, sum);
    return rc;
}

/* The sidecar, if there is one: *found = 0 when none. Its lines must describe every
 * channel of the file, in order. */
static int descs_from_sidecar(const char *path, int channels, chan_desc *d, int *found)
{
    char sidecar[4200];
    *found = 0;
    FILE *fp = open_sidecar(path, sidecar, sizeof sidecar);
    if (fp == NULL)
        return GB_OK;
    *found = 1;
    /* A line is a name and three short fields: 4 KiB is generous, and a bound keeps a
     * sidecar that is not text (a device, a binary file) from growing without end. */
    enum { LINE_MAX_BYTES = 4096 };
    char line[LINE_MAX_BYTES + 2];
    size_t lineno = 0, count = 0;
    int rc = GB_OK;
    struct stat st;
    if (fstat(fileno(fp), &st) != 0 || !S_ISREG(st.st_mode))
        rc = gb_error_set(GB_EDATA, "sidecar '%s' is not a regular file", sidecar);
    /* the checksum line (docs/io.md "Checksums and corruption"): the last one */
    uint32_t crc = 0, crc_before = 0, sum_audio = 0, sum_sidecar = 0;
    long long sum_bytes = -1;
    size_t sum_line = 0;
    int sum_promised = 0;
    while (rc == GB_OK && fgets(line, sizeof line, fp) != NULL) {
        lineno++;
        size_t len = strlen(line);
        if (lineno == 1)
            sum_promised = says_checksum_follows(line, len);
        crc_before = crc;
        crc = gb_io_crc32(crc, line, len);
        if (len > LINE_MAX_BYTES) {
            rc = gb_error_set(GB_EDATA, "sidecar '%s' line %zu: longer than %d bytes (not a "
                              "sidecar?)", sidecar, lineno, (int)LINE_MAX_BYTES);
            break;
        }
        /* fgets stops at a newline, the end or a full buffer: a line that ends
         * otherwise held a NUL byte, which strlen stopped at */
        if (!feof(fp) && (len == 0 || line[len - 1] != '\n')) {
            rc = gb_error_set(GB_EDATA, "sidecar '%s' line %zu: not text (a NUL byte)", sidecar, lineno);
            break;
        }
        if (sum_line > 0) {
            char *q = line;
            while (isspace((unsigned char)*q))
                q++;
            if (*q != '\0') {
                rc = gb_error_set(GB_EDATA, "sidecar '%s' line %zu: text after its checksum line "
                                  "%zu (gearbench ends the sidecar with it): the sidecar is corrupt "
                                  "or was edited", sidecar, lineno, sum_line);
                break;
            }
            continue;
        }
        if (strncmp(line, GB_IO_AUDIO_SUM_PREFIX, sizeof GB_IO_AUDIO_SUM_PREFIX - 1) == 0) {
            char tail[2];
            unsigned a = 0, c = 0;
            int k = -1;
            /* exactly "audio=%08x bytes=%lld sidecar=%08x\n" */
            if (sscanf(line + sizeof GB_IO_AUDIO_SUM_PREFIX - 1, "audio=%8x bytes=%lld sidecar=%8x%n%1[\n]",
                       &a, &sum_bytes, &c, &k, tail) != 4 || k < 0 || line[sizeof GB_IO_AUDIO_SUM_PREFIX - 1 + (size_t)k + 1] != '\0' ||
                sum_bytes <= 0) {
                rc = gb_error_set(GB_EDATA, "sidecar '%s' line %zu: a malformed checksum line "
                                  "(expected '" GB_IO_AUDIO_SUM_PREFIX "audio=HEX bytes=N sidecar=HEX'): "
                                  "the sidecar is corrupt", sidecar, lineno);
                break;
            }
            sum_audio = a;
            sum_sidecar = c;
            sum_line = lineno;
            continue;
        }
        char *hash = strchr(line, '#');
        if (hash != NULL)
            *hash = '\0';
        char *p = line;
        while (isspace((unsigned char)*p))
            p++;
        if (*p == '\0')
            continue;
        if (count < (size_t)channels)
            rc = parse_sidecar_line(p, sidecar, lineno, &d[count]);
        count++;
    }
    if (rc == GB_OK && ferror(fp))
        rc = gb_error_set(GB_EIO, "cannot read sidecar '%s': %s", sidecar, strerror(errno));
    fclose(fp);
    if (rc == GB_OK && count != (size_t)channels)
        rc = gb_error_set(GB_EDATA, "sidecar '%s' describes %zu channel%s but '%s' has %d",
                          sidecar, count, count == 1 ? "" : "s", path, channels);
    size_t dup;
    if (rc == GB_OK && !names_unique(d, (size_t)channels, &dup))
        rc = gb_error_set(GB_EDATA, "sidecar '%s': channel name '%s' appears twice", sidecar, d[dup].name);
    if (rc == GB_OK && sum_promised && sum_line == 0)
        rc = gb_error_set(GB_EDATA, "sidecar '%s' lacks its checksum line (its first line says "
                          "gearbench wrote one last): the sidecar is truncated or corrupt", sidecar);
    if (rc == GB_OK && sum_line > 0 && crc_before != sum_sidecar)
        rc = gb_error_set(GB_EDATA, "sidecar '%s': checksum mismatch: the sidecar is corrupt (the "
                          "CRC-32 of its lines before line %zu is %08" PRIx32 ", that line says %08"
                          PRIx32 ")", sidecar, sum_line, crc_before, sum_sidecar);
    if (rc == GB_OK && sum_line > 0)
        rc = verify_audio(path, sidecar, sum_bytes, sum_audio);
    return rc;
}

static int descs_default(int channels, chan_desc *d)
{
    for (int i = 0; i < channels; i++) {
        char name[32];
        snprintf(name, sizeof name, "ch%d", i);
        d[i].name = strdup(name);
        d[i].unit = strdup("");
        d[i].scale = 1.0;
        if (d[i].name == NULL || d[i].unit == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
    }
    return GB_OK;
}

/* Grow one channel's buffer; glibc moves large blocks with mremap, so this does not
 * copy the data already read. The first reservation (the header's frame count, or a
 * bound on it) is a big allocation: huge pages, as the HDF5 reader's channels. */
static int reserve(double **buf, size_t *cap, size_t need, const char *name)
{
    if (need <= *cap)
        return GB_OK;
    size_t new_cap = *cap + *cap / 2;
    if (new_cap < need)
        new_cap = need;
    size_t bytes;
    if (gb_io_mul_size(new_cap, sizeof **buf, &bytes, "channel") != GB_OK)
        return GB_ENOMEM;
    double *p = *buf == NULL ? gb_big_alloc(bytes) : realloc(*buf, bytes);
    if (p == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory for channel '%s' (%zu samples)", name, new_cap);
    *buf = p;
    *cap = new_cap;
    return GB_OK;
}

/* A WAV/RF64/W64 whose header claims more bytes than the file holds was cut short (a
 * copy or a write that did not finish): libsndfile reads what there is and says so only
 * in its log, as "data : 192000 (should be 95978)" (WAV) or "riff : 4104 (should be
 * 2052)" / "Riff size : 4096 (should be 2044)" (W64, RF64). A claim of all ones is a
 * streaming writer's stand-in for "unknown", and a WAV RIFF size 8 bytes too large a common
 * writer's slip (the whole file's size): neither is a truncation. */
static int header_truncated(SNDFILE *sf, const char *path)
{
    char log[8192];
    log[0] = '\0';
    sf_command(sf, SFC_GET_LOG_INFO, log, sizeof log);
    static const char *const labels[] = { "data : ", "RIFF : ", "riff : ", "Riff size : " };
    for (const char *line = log; *line != '\0'; line = strchr(line, '\n') ? strchr(line, '\n') + 1 : "") {
        while (*line == ' ')
            line++;
        for (size_t k = 0; k < sizeof labels / sizeof *labels; k++) {
            const size_t n = strlen(labels[k]);
            unsigned long long claimed = 0, holds = 0;
            if (strncmp(line, labels[k], n) != 0 ||
                sscanf(line + n, "%llu (should be %llu)", &claimed, &holds) != 2)
                continue;
            const unsigned long long slack = k == 1 ? 8 : 0;   /* WAV's RIFF only */
            if (claimed > holds + slack && claimed != 0xFFFFFFFFull && claimed != ~0ull)
                return gb_error_set(GB_EDATA, "'%s' is truncated: its header announces %llu bytes "
                                    "of %s, the file holds %llu (a copy or a recording that did "
                                    "not finish)", path, claimed, k == 0 ? "data" : "content",
                                    holds);
        }
    }
    return GB_OK;
}

/* Open `path` with libsndfile and name its channels (--names, the sidecar, else ch0..):
 * *sf, *info and *d[info->channels] for the caller (sf_close, descs_free); the
 * selection checked. GB_OK or an error with nothing left open. */
static int sndfile_open_named(const char *path, const gb_read_options *opt, SNDFILE **sf_out,
                              SF_INFO *info_out, chan_desc **d_out)
{
    SF_INFO info;
    memset(&info, 0, sizeof info);
    SNDFILE *sf = sf_open(path, SFM_READ, &info);
    if (sf == NULL)
        return gb_error_set(GB_ENOINPUT, "cannot read '%s' as audio: %s", path, sf_strerror(NULL));
    int rc = header_truncated(sf, path);
    if (rc == GB_OK && (info.channels <= 0 || info.channels > MAX_CHANNELS))
        rc = gb_error_set(GB_EDATA, "'%s': %d channels (expected 1 to %d)", path, info.channels, MAX_CHANNELS);
    else if (rc == GB_OK && info.samplerate <= 0)
        rc = gb_error_set(GB_EDATA, "'%s': sample rate %d Hz", path, info.samplerate);
    else if (rc == GB_OK && info.frames < 0)
        rc = gb_error_set(GB_EDATA, "'%s': %lld frames", path, (long long)info.frames);
    int nch = rc == GB_OK ? info.channels : 0;
    chan_desc *d = nch ? calloc((size_t)nch, sizeof *d) : NULL;
    if (rc == GB_OK && d == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    if (rc == GB_OK) {
        int found = 0;
        if (opt != NULL && opt->names != NULL)
            rc = descs_from_names(opt->names, path, nch, d);
        else if ((rc = descs_from_sidecar(path, nch, d, &found)) == GB_OK && !found)
            rc = descs_default(nch, d);
    }
    if (rc == GB_OK) {
        const char **names = malloc((size_t)nch * sizeof *names);
        if (names == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
        } else {
            for (int i = 0; i < nch; i++)
                names[i] = d[i].name;
            rc = gb_io_selection_missing(opt, path, names, (size_t)nch);
            free(names);
        }
    }
    if (rc != GB_OK) {
        descs_free(d, (size_t)nch);
        sf_close(sf);
        return rc;
    }
    *sf_out = sf;
    *info_out = info;
    *d_out = d;
    return GB_OK;
}

gb_recording *gb_io_read_sndfile(const char *path, off_t file_size, const gb_read_options *opt)
{
    SF_INFO info;
    SNDFILE *sf = NULL;
    chan_desc *d = NULL;
    int rc = sndfile_open_named(path, opt, &sf, &info, &d);
    if (rc != GB_OK)
        return NULL;
    int nch = info.channels;

    /* Per selected channel: its buffer and where it sits in a frame. */
    double **out = rc == GB_OK ? calloc((size_t)nch, sizeof *out) : NULL;
    size_t *cap = rc == GB_OK ? calloc((size_t)nch, sizeof *cap) : NULL;
    double *block = NULL;
    size_t block_frames = BLOCK_SAMPLES / (size_t)(nch ? nch : 1);
    if (block_frames == 0)
        block_frames = 1;
    if (rc == GB_OK && (out == NULL || cap == NULL ||
                        (block = malloc(block_frames * (size_t)nch * sizeof *block)) == NULL))
        rc = gb_error_set(GB_ENOMEM, "out of memory");

    /* The header's frame count is a claim; for compressed formats the file may hold
     * far fewer. Reserve what the file could plausibly hold, grow if it holds more. */
    size_t initial = 0;
    if (rc == GB_OK) {
        int major = info.format & SF_FORMAT_TYPEMASK, sub = info.format & SF_FORMAT_SUBMASK;
        int is_pcm = sub >= SF_FORMAT_PCM_S8 && sub <= SF_FORMAT_DOUBLE && major != SF_FORMAT_FLAC &&
                     major != SF_FORMAT_OGG && major != SF_FORMAT_MPEG;
        double bound = (double)file_size / (double)nch * (is_pcm ? 1.0 : 64.0) + 4096.0;
        initial = (double)info.frames < bound ? (size_t)info.frames : (size_t)bound;
        for (int i = 0; rc == GB_OK && i < nch; i++)
            if (gb_io_selected(opt, d[i].name) && initial > 0)
                rc = reserve(&out[i], &cap[i], initial, d[i].name);
    }

    /* Float files are read as floats (the values as stored, no conversion in
     * libsndfile), everything else as doubles (integer PCM normalised to [-1, 1) by
     * libsndfile, as before; 32-bit integers would not fit a float). Each block is
     * spread over the selected channels in one pass over its frames. */
    const int as_float = (info.format & SF_FORMAT_SUBMASK) == SF_FORMAT_FLOAT;
    float *fblock = NULL;
    if (rc == GB_OK && as_float &&
        (fblock = malloc(block_frames * (size_t)nch * sizeof *fblock)) == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    size_t total = 0;
    while (rc == GB_OK) {
        sf_count_t got = as_float ? sf_readf_float(sf, fblock, (sf_count_t)block_frames)
                                  : sf_readf_double(sf, block, (sf_count_t)block_frames);
        if (got <= 0)
            break;
        for (int i = 0; rc == GB_OK && i < nch; i++)
            if (gb_io_selected(opt, d[i].name))
                rc = reserve(&out[i], &cap[i], total + (size_t)got, d[i].name);
        if (rc != GB_OK)
            break;
        for (int i = 0; i < nch; i++) {
            if (!gb_io_selected(opt, d[i].name))
                continue;
            double *dst = out[i] + total, sc = d[i].scale;
            if (as_float) {
                const float *src = fblock + i;
                for (sf_count_t k = 0; k < got; k++)
                    dst[k] = (double)src[k * nch] * sc;
            } else {
                const double *src = block + i;
                for (sf_count_t k = 0; k < got; k++)
                    dst[k] = src[k * nch] * sc;
            }
        }
        total += (size_t)got;
    }
    free(fblock);
    if (rc == GB_OK && sf_error(sf) != SF_ERR_NO_ERROR)
        rc = gb_error_set(GB_EDATA, "'%s': cannot read the audio data: %s", path, sf_strerror(sf));
    if (rc == GB_OK && info.frames < SF_COUNT_MAX && total < (size_t)info.frames)
        rc = gb_error_set(GB_EDATA, "'%s' is truncated: its header announces %lld frames, "
                          "only %zu could be read", path, (long long)info.frames, total);
    free(block);
    sf_close(sf);

    gb_recording *rec = rc == GB_OK ? gb_recording_create() : NULL;
    if (rc == GB_OK && rec == NULL)
        rc = GB_ENOMEM;
    for (int i = 0; rc == GB_OK && i < nch; i++) {
        if (!gb_io_selected(opt, d[i].name))
            continue;
        /* Give back what a generous reservation did not use. */
        if (total > 0 && cap[i] > total) {
            double *p = realloc(out[i], total * sizeof *p);
            if (p != NULL)
                out[i] = p;
        }
        rc = gb_recording_add_owned(rec, d[i].name, d[i].unit, (double)info.samplerate,
                                    total > 0 ? out[i] : NULL, total);
        if (total == 0)
            free(out[i]);
        out[i] = NULL;
        if (rc == GB_OK && d[i].ppr > 0)
            rc = gb_recording_set_ppr(rec, gb_recording_count(rec) - 1, d[i].ppr);
    }
    for (int i = 0; out != NULL && i < nch; i++)
        free(out[i]);
    free(out);
    free(cap);
    descs_free(d, (size_t)nch);
    if (rc != GB_OK) {
        gb_recording_destroy(rec);
        return NULL;
    }
    return rec;
}

/* ---- the driver ---- */

/* Whatever libsndfile opens, except its MATLAB/Octave majors: a MAT file is read by
 * the MAT driver (libsndfile would take its first matrix for audio). */
static int probe_sndfile(const gb_io_probe *p)
{
    SF_INFO info;
    memset(&info, 0, sizeof info);
    SNDFILE *sf = sf_open(p->path, SFM_READ, &info);
    if (sf == NULL)
        return 0;
    sf_close(sf);
    const int major = info.format & SF_FORMAT_TYPEMASK;
    return major != SF_FORMAT_MAT4 && major != SF_FORMAT_MAT5;
}

/* ---- reading ranges: uncompressed audio, seekable ----
 * A PCM or float file is read where it is asked for: sf_seek to the frame, then the
 * frames through a cache of two blocks of CACHE_FRAMES whole frames (every channel), so
 * that channels walked side by side (the chain's resampler, info's statistics) read the
 * file once, also where their windows straddle a block's end.
 * The values are those of the whole read, to the bit: the same libsndfile call per
 * frame (floats as floats, the rest as doubles) times the same scale. FLAC is read the
 * same way (libFLAC seeks to a frame through the seek table, else by bisection, and
 * decodes from there; a read that follows the last one does not seek), when its frame
 * count is plausible (open_ranges). Ogg Vorbis and MPEG audio are read in ranges too when
 * their frame count (a claim: Ogg's last granule position, MPEG's header or estimate)
 * is where the stream ends (claim_is_end): Vorbis seeks by bisecting the pages and gives
 * the forward read's samples after a seek (bench/gen_compressed_audio.py --seek-check:
 * 12 ms a seek and read of 64 Ki frames of 8 channels); an MPEG seek back to frame 0
 * gives other samples than the first read (1.8e-7 apart: the decoder's start), so an MPEG
 * file is never seeked: a read behind the decoder opens the file again and decodes
 * forward, a gap ahead is decoded and dropped (the chain's reads are forward). */
enum { CACHE_FRAMES = 65536 };

typedef struct snd_reader {
    gb_io_reader base;
    SNDFILE *sf;
    char *path;
    int nch;            /* the file's channels */
    int as_float;
    size_t frames;
    int *col;           /* [base.n]: the file column of each selected channel */
    double *scale;      /* [base.n] */
    double *cache;      /* [CACHE_FRAMES * nch]: frames [c0, c1) interleaved (the block in use) */
    float *fcache;
    size_t c0, c1;
    /* two blocks, the one in use and the one before it, so that channels read side by
     * side in windows that straddle a block's end do not send the decoder back (a seek
     * of a coded stream decodes again: Ogg, FLAC, MPEG) */
    double *dbuf[2];
    float *fbuf[2];
    size_t b0[2], b1[2];
    int cur;
    size_t pos;         /* the frame libsndfile reads next (SIZE_MAX: unknown) */
    int forward_only;   /* MPEG: never sf_seek; reopen and decode forward */
} snd_reader;

static void snd_close(gb_io_reader *r)
{
    snd_reader *s = (snd_reader *)r;
    if (s->sf != NULL)
        sf_close(s->sf);
    for (size_t i = 0; s->base.ch != NULL && i < s->base.n; i++) {
        free((char *)s->base.ch[i].name);
        free((char *)s->base.ch[i].unit);
    }
    free(s->base.ch);
    free(s->col);
    free(s->scale);
    for (int k = 0; k < 2; k++) {
        free(s->dbuf[k]);
        free(s->fbuf[k]);
    }
    free(s->path);
    free(s);
}

/* block k in use */
static void snd_use(snd_reader *s, int k)
{
    s->cur = k;
    s->cache = s->dbuf[k];
    s->fcache = s->fbuf[k];
    s->c0 = s->b0[k];
    s->c1 = s->b1[k];
}

/* MPEG: the decoder at frame f by decoding forward, from the file's start when f is
 * behind it (a fresh open reads what gb_io_read_sndfile reads); the cache is scratch. */
static int snd_forward_to(snd_reader *s, size_t f)
{
    if (s->pos == SIZE_MAX || s->pos > f) {
        sf_close(s->sf);
        SF_INFO info;
        memset(&info, 0, sizeof info);
        s->sf = sf_open(s->path, SFM_READ, &info);
        if (s->sf == NULL)
            return gb_error_set(GB_EIO, "cannot open '%s' again: %s", s->path, sf_strerror(NULL));
        if (info.channels != s->nch || (size_t)info.frames != s->frames)
            return gb_error_set(GB_EDATA, "'%s' changed while it was read", s->path);
        s->pos = 0;
    }
    while (s->pos < f) {
        const size_t m = f - s->pos < CACHE_FRAMES ? f - s->pos : CACHE_FRAMES;
        if (sf_readf_double(s->sf, s->cache, (sf_count_t)m) != (sf_count_t)m) {
            s->pos = SIZE_MAX;
            return gb_error_set(GB_EDATA, "'%s' is truncated or corrupt: frame %zu cannot be read: %s",
                                s->path, f, sf_strerror(s->sf));
        }
        s->pos += m;
    }
    return GB_OK;
}

/* Does a compressed stream end where its frame count says (the last frame reads, and
 * nothing after it)? The decoder is left at an unknown frame. */
static int claim_is_end(SNDFILE *sf, sf_count_t frames, int nch)
{
    double *b = malloc(2 * (size_t)nch * sizeof *b);
    int ok = b != NULL && frames > 0 && sf_seek(sf, frames - 1, SEEK_SET) == frames - 1 &&
             sf_readf_double(sf, b, 2) == 1;
    free(b);
    return ok;
}

/* the block not in use holds frames [f, f + CACHE_FRAMES) (or up to the end), and is
 * the one in use */
static int snd_fill(snd_reader *s, size_t f)
{
    size_t want = s->frames - f < CACHE_FRAMES ? s->frames - f : CACHE_FRAMES;
    const int k = !s->cur;
    s->b0[k] = s->b1[k] = 0;
    snd_use(s, k);
    /* a seek only where the reads are not already: FLAC's seek decodes from the nearest
     * seek point (or bisects the file without a seek table) */
    if (s->pos != f && s->forward_only) {
        int rc = snd_forward_to(s, f);
        if (rc != GB_OK)
            return rc;
    } else if (s->pos != f) {
        s->pos = SIZE_MAX;
        if (sf_seek(s->sf, (sf_count_t)f, SEEK_SET) != (sf_count_t)f)
            return gb_error_set(GB_EDATA, "'%s': cannot seek to frame %zu: %s", s->path, f, sf_strerror(s->sf));
    }
    sf_count_t got = s->as_float ? sf_readf_float(s->sf, s->fcache, (sf_count_t)want)
                                 : sf_readf_double(s->sf, s->cache, (sf_count_t)want);
    s->pos = got == (sf_count_t)want ? f + want : SIZE_MAX;
    if (got < 0 || (size_t)got < want) {
        const size_t have = f + (size_t)(got < 0 ? 0 : got);
        if (sf_error(s->sf) != SF_ERR_NO_ERROR)
            return gb_error_set(GB_EDATA, "'%s' is truncated or corrupt: its header announces %zu "
                                "frames, frame %zu cannot be read: %s", s->path, s->frames, have,
                                sf_strerror(s->sf));
        return gb_error_set(GB_EDATA, "'%s' is truncated: its header announces %zu frames, "
                            "only %zu could be read", s->path, s->frames, have);
    }
    s->c0 = s->b0[k] = f;
    s->c1 = s->b1[k] = f + want;
    return GB_OK;
}

static int snd_read(gb_io_reader *r, size_t i, size_t o, double *out, size_t len)
{
    snd_reader *s = (snd_reader *)r;
    const size_t nch = (size_t)s->nch, col = (size_t)s->col[i];
    const double sc = s->scale[i];
    while (len > 0) {
        if (!(o >= s->c0 && o < s->c1)) {
            const int k = !s->cur;
            if (o >= s->b0[k] && o < s->b1[k]) {
                snd_use(s, k);
            } else {
                int rc = snd_fill(s, o / CACHE_FRAMES * CACHE_FRAMES);
                if (rc != GB_OK)
                    return rc;
            }
        }
        size_t m = s->c1 - o < len ? s->c1 - o : len, k0 = o - s->c0;
        if (s->as_float) {
            const float *src = s->fcache + k0 * nch + col;
            for (size_t k = 0; k < m; k++)
                out[k] = (double)src[k * nch] * sc;
        } else {
            const double *src = s->cache + k0 * nch + col;
            for (size_t k = 0; k < m; k++)
                out[k] = src[k * nch] * sc;
        }
        out += m;
        o += m;
        len -= m;
    }
    return GB_OK;
}

static const gb_io_reader_ops snd_ops = { .close = snd_close, .read = snd_read };

/* NULL with GB_OK: not a format read in ranges (read whole instead) */
static gb_io_reader *open_ranges(const char *path, off_t size, const gb_read_options *opt)
{
    SF_INFO info;
    SNDFILE *sf = NULL;
    chan_desc *d = NULL;
    if (sndfile_open_named(path, opt, &sf, &info, &d) != GB_OK)
        return NULL;
    const int major = info.format & SF_FORMAT_TYPEMASK, sub = info.format & SF_FORMAT_SUBMASK;
    const int nch = info.channels;
    /* PCM and float: a frame is at least one byte. FLAC (whose frame count is its
     * STREAMINFO's claim, 0 for "unknown"): a FLAC frame of up to 65535 samples takes at
     * least 8 bytes (its header, one subframe byte per channel, its CRC-16), so a claim
     * beyond 8192 samples a byte is impossible; such a file is read whole (its reader
     * grows with what the file really holds). Ogg Vorbis and MPEG: the same bound, and
     * the stream must end where the claim says (claim_is_end), else read whole. */
    const int flac = major == SF_FORMAT_FLAC;
    const int coded = (major == SF_FORMAT_OGG && sub == SF_FORMAT_VORBIS) || major == SF_FORMAT_MPEG;
    const int ranged = info.seekable &&
                       (coded ? info.frames > 0 && (double)info.frames <= 8192.0 * (double)size &&
                                    claim_is_end(sf, info.frames, nch)
                              : sub >= SF_FORMAT_PCM_S8 && sub <= SF_FORMAT_DOUBLE &&
                                    major != SF_FORMAT_OGG && major != SF_FORMAT_MPEG &&
                                    (flac ? info.frames > 0 && (double)info.frames <= 8192.0 * (double)size
                                          : (double)info.frames * nch <= (double)size));
    if (!ranged) {
        descs_free(d, (size_t)nch);
        sf_close(sf);
        gb_error_clear();
        return NULL;
    }
    snd_reader *s = calloc(1, sizeof *s);
    size_t n = 0;
    for (int i = 0; i < nch; i++)
        n += gb_io_selected(opt, d[i].name) != 0;
    int rc = GB_OK;
    if (s == NULL || (s->path = strdup(path)) == NULL ||
        (s->base.ch = calloc(n ? n : 1, sizeof *s->base.ch)) == NULL ||
        (s->col = calloc(n ? n : 1, sizeof *s->col)) == NULL ||
        (s->scale = calloc(n ? n : 1, sizeof *s->scale)) == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    if (rc == GB_OK) {
        s->sf = sf;
        sf = NULL;
        s->pos = coded ? SIZE_MAX : 0;   /* claim_is_end moved the decoder */
        s->forward_only = major == SF_FORMAT_MPEG;
        s->nch = nch;
        s->frames = (size_t)info.frames;
        s->as_float = sub == SF_FORMAT_FLOAT;
        for (int k = 0; k < 2 && rc == GB_OK; k++) {
            if (s->as_float)
                s->fbuf[k] = malloc((size_t)CACHE_FRAMES * (size_t)nch * sizeof *s->fbuf[k]);
            else
                s->dbuf[k] = malloc((size_t)CACHE_FRAMES * (size_t)nch * sizeof *s->dbuf[k]);
            if (s->fbuf[k] == NULL && s->dbuf[k] == NULL)
                rc = gb_error_set(GB_ENOMEM, "out of memory");
        }
        snd_use(s, 0);
    }
    for (int i = 0; rc == GB_OK && i < nch; i++) {
        if (!gb_io_selected(opt, d[i].name))
            continue;
        gb_channel *c = &s->base.ch[s->base.n];
        c->name = d[i].name;
        c->unit = d[i].unit;
        d[i].name = d[i].unit = NULL;
        c->sample_rate = (double)info.samplerate;
        c->length = s->frames;
        c->ppr = d[i].ppr;
        s->col[s->base.n] = i;
        s->scale[s->base.n] = d[i].scale;
        s->base.n++;
    }
    descs_free(d, (size_t)nch);
    if (sf != NULL)
        sf_close(sf);
    if (s != NULL)
        s->base.ops = &snd_ops;
    if (rc != GB_OK) {
        if (s != NULL)
            snd_close(&s->base);
        return NULL;
    }
    return &s->base;
}

static gb_io_reader *open_sndfile(const char *path, off_t size, const gb_read_options *opt)
{
    gb_error_clear();
    gb_io_reader *r = open_ranges(path, size, opt);
    if (r != NULL || gb_error_code() != GB_OK)
        return r;
    return gb_io_memory_reader(gb_io_read_sndfile(path, size, opt));
}

/* ---- writing: WAV / W64 / RF64 (float or double), FLAC (24 bit) + the sidecar ---- */

static const char *const sndfile_extensions[] = { ".wav", ".w64", ".rf64", ".flac", NULL };

/* A sidecar field is one word; one with spaces inside is written in double quotes, so
 * it must hold no quote, no '#' (a comment), no control character, and not be blank. */
static int sidecar_word(const char *s)
{
    int visible = 0;
    for (; *s; s++) {
        if (*s == '"' || *s == '#' || iscntrl((unsigned char)*s))
            return 0;
        visible |= *s != ' ';
    }
    return visible;
}

static void sidecar_put_word(FILE *fp, const char *s)
{
    fprintf(fp, strchr(s, ' ') != NULL ? "\"%s\"" : "%s", s);
}

static int check_audio_writable(const gb_channel *ch, size_t n, const char *path)
{
    if (n == 0 || n > MAX_CHANNELS)
        return gb_error_set(GB_EINVAL, "cannot write '%s': audio holds 1 to %d channels, not %zu",
                            path, MAX_CHANNELS, n);
    const double rate = ch[0].sample_rate;
    const size_t len = ch[0].length;
    for (size_t i = 0; i < n; i++) {
        const gb_channel *c = &ch[i];
        if (c->sample_rate != rate || c->length != len)
            return gb_error_set(GB_EINVAL, "cannot write '%s' as audio: channel '%s' has %zu samples "
                                "at %g Hz, the first %zu at %g Hz (audio needs one rate and length; "
                                "write HDF5, MAT or TDMS)", path, c->name, c->length, c->sample_rate,
                                len, rate);
        if (!sidecar_word(c->name) || (c->unit[0] != '\0' && !sidecar_word(c->unit)))
            return gb_error_set(GB_EINVAL, "cannot write '%s' as audio: the sidecar needs names and "
                                "units without '#', quotes or control characters ('%s' [%s])", path, c->name, c->unit);
    }
    if (!(rate >= 1.0 && rate <= INT_MAX && rate == floor(rate)))
        return gb_error_set(GB_EINVAL, "cannot write '%s' as audio: its rate %.17g Hz is not a whole "
                            "number of Hz (audio stores an integer rate; write HDF5, MAT or TDMS)",
                            path, rate);
    return GB_OK;
}

static int major_of(const char *path)
{
    const size_t plen = strlen(path);
    if (plen >= 4 && strcasecmp(path + plen - 4, ".w64") == 0)
        return SF_FORMAT_W64;
    if (plen >= 5 && strcasecmp(path + plen - 5, ".rf64") == 0)
        return SF_FORMAT_RF64;
    if (plen >= 5 && strcasecmp(path + plen - 5, ".flac") == 0)
        return SF_FORMAT_FLAC;
    return SF_FORMAT_WAV;
}

/* An audio file being written: the audio through a temporary file (sf_open_fd on it),
 * the sidecar PATH.channels beside it, each renamed into place at the end. */
typedef struct audio_out {
    char *path;
    size_t n;
    char **name, **unit;
    int *ppr;
    double *scale;          /* [n]: the sidecar's; the samples are divided by it */
    gb_atomic_file *af, *sc;
    FILE *fp;
    SNDFILE *sf;
    double *block;          /* [frames * n] */
    size_t frames;
} audio_out;

static void audio_out_free(audio_out *a)
{
    if (a == NULL)
        return;
    if (a->sf != NULL)
        sf_close(a->sf);
    gb_atomic_abort(a->af);
    gb_atomic_abort(a->sc);
    for (size_t i = 0; i < a->n; i++) {
        if (a->name != NULL)
            free(a->name[i]);
        if (a->unit != NULL)
            free(a->unit[i]);
    }
    free(a->name);
    free(a->unit);
    free(a->ppr);
    free(a->scale);
    free(a->block);
    free(a->path);
    free(a);
}

/* Open the output: float/double WAV keeps the values as they are (scale NULL: 1); FLAC
 * is integer, each channel divided by scale[i] (its peak) and quantised to 24 bits. */
static int audio_begin(audio_out **out, const char *path, const gb_write_options *opt, const gb_channel *ch,
                       size_t n, const double *scale)
{
    int rc = check_audio_writable(ch, n, path);
    if (rc != GB_OK)
        return rc;
    const int major = major_of(path), flac = major == SF_FORMAT_FLAC;
    const int sub = flac ? SF_FORMAT_PCM_24 : opt->float32 ? SF_FORMAT_FLOAT : SF_FORMAT_DOUBLE;
    /* a WAV over 4 GiB becomes RF64 (libsndfile's auto downgrade keeps the rest WAV) */
    SF_INFO info = { .samplerate = (int)ch[0].sample_rate, .channels = (int)n,
                     .format = (major == SF_FORMAT_WAV ? SF_FORMAT_RF64 : major) | sub };
    if (!sf_format_check(&info))
        return gb_error_set(GB_EINVAL, "cannot write '%s': libsndfile refuses %zu channels at %g Hz "
                            "in this format", path, n, ch[0].sample_rate);
    audio_out *a = calloc(1, sizeof *a);
    if (a == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    a->frames = (size_t)BLOCK_SAMPLES / n ? (size_t)BLOCK_SAMPLES / n : 1;
    if ((a->path = strdup(path)) == NULL || (a->name = calloc(n, sizeof *a->name)) == NULL ||
        (a->unit = calloc(n, sizeof *a->unit)) == NULL || (a->ppr = calloc(n, sizeof *a->ppr)) == NULL ||
        (a->scale = calloc(n, sizeof *a->scale)) == NULL ||
        (a->block = malloc(a->frames * n * sizeof *a->block)) == NULL) {
        audio_out_free(a);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    a->n = n;
    for (size_t i = 0; i < n; i++) {
        a->name[i] = strdup(ch[i].name);
        a->unit[i] = strdup(ch[i].unit);
        a->ppr[i] = ch[i].ppr;
        a->scale[i] = scale != NULL ? scale[i] : 1.0;
        if (a->name[i] == NULL || a->unit[i] == NULL) {
            audio_out_free(a);
            return gb_error_set(GB_ENOMEM, "out of memory");
        }
    }
    char sidecar[4200];
    snprintf(sidecar, sizeof sidecar, "%s.channels", path);
    if ((a->af = gb_atomic_open(path)) == NULL || (a->sc = gb_atomic_open(sidecar)) == NULL) {
        rc = gb_error_code();
        audio_out_free(a);
        return rc;
    }
    a->fp = gb_atomic_stream(a->af);
    fflush(a->fp);
    a->sf = sf_open_fd(fileno(a->fp), SFM_WRITE, &info, 0);
    if (a->sf == NULL) {
        rc = gb_error_set(GB_ECANTCREAT, "cannot write '%s': %s", path, sf_strerror(NULL));
        audio_out_free(a);
        return rc;
    }
    if (major == SF_FORMAT_WAV)
        sf_command(a->sf, SFC_RF64_AUTO_DOWNGRADE, NULL, SF_TRUE);
    /* FLAC's and the integer formats' conversion must not clip or rescale */
    sf_command(a->sf, SFC_SET_CLIPPING, NULL, SF_TRUE);
    *out = a;
    return GB_OK;
}

/* frames [first, first + m): x[i][k] is channel i's sample first + k */
static int audio_rows(audio_out *a, size_t m, const double *const *x)
{
    const size_t n = a->n;
    for (size_t k0 = 0; k0 < m; k0 += a->frames) {
        const size_t f = m - k0 < a->frames ? m - k0 : a->frames;
        for (size_t k = 0; k < f; k++)
            for (size_t i = 0; i < n; i++)
                a->block[k * n + i] = x[i][k0 + k] / a->scale[i];
        if (sf_writef_double(a->sf, a->block, (sf_count_t)f) != (sf_count_t)f)
            return gb_error_set(GB_EIO, "cannot write '%s': %s", a->path, sf_strerror(a->sf));
    }
    return GB_OK;
}

/* Close the audio, write the sidecar (names, units, scales, ppr, then the checksums of
 * the audio and of the sidecar's lines) and rename both into place; a is freed. */
static int audio_finish(audio_out *a)
{
    int rc = GB_OK;
    if (sf_close(a->sf) != 0)
        rc = gb_error_set(GB_EIO, "cannot write '%s': %s", a->path, sf_strerror(NULL));
    a->sf = NULL;
    char *text = NULL;
    size_t text_len = 0;
    FILE *mem = rc == GB_OK ? open_memstream(&text, &text_len) : NULL;
    if (rc == GB_OK && mem == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    if (mem != NULL) {
        fprintf(mem, SIDECAR_SUM_HEAD "%s" SIDECAR_SUM_TAIL, a->path);
        for (size_t i = 0; i < a->n; i++)
        {
            sidecar_put_word(mem, a->name[i]);
            fputc(' ', mem);
            sidecar_put_word(mem, a->unit[i][0] ? a->unit[i] : "-");
            fprintf(mem, " %.17g %d\n", a->scale[i], a->ppr[i]);
        }
        if (fclose(mem) != 0 && rc == GB_OK)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
    }
    /* lseek: libsndfile wrote through the descriptor, the stream is still at 0 */
    off_t audio_bytes = rc == GB_OK ? lseek(fileno(a->fp), 0, SEEK_END) : -1;
    if (rc == GB_OK && (audio_bytes < 0 || fseeko(a->fp, 0, SEEK_END) != 0))
        rc = gb_error_set(GB_EIO, "cannot write '%s': %s", a->path, strerror(errno));
    uint32_t audio_crc = 0;
    if (rc == GB_OK)
        rc = gb_io_crc32_fd(fileno(a->fp), audio_bytes, a->path, &audio_crc);
    if (rc == GB_OK) {
        FILE *sfp = gb_atomic_stream(a->sc);
        fwrite(text, 1, text_len, sfp);
        fprintf(sfp, GB_IO_AUDIO_SUM_PREFIX "audio=%08" PRIx32 " bytes=%lld sidecar=%08" PRIx32 "\n",
                audio_crc, (long long)audio_bytes, gb_io_crc32(0, text, text_len));
    }
    free(text);
    if (rc == GB_OK) {
        rc = gb_atomic_commit(a->af);
        a->af = NULL;
    }
    if (rc == GB_OK) {
        rc = gb_atomic_commit(a->sc);
        a->sc = NULL;
    }
    audio_out_free(a);
    return rc;
}

/* The whole recording: FLAC's scale is each channel's peak (finite values only). */
static int write_sndfile(const gb_recording *rec, const char *path, const gb_write_options *opt)
{
    const size_t n = gb_recording_count(rec);
    gb_channel *ch = calloc(n ? n : 1, sizeof *ch);
    const double **x = calloc(n ? n : 1, sizeof *x);
    double *scale = calloc(n ? n : 1, sizeof *scale);
    int rc = ch == NULL || x == NULL || scale == NULL ? gb_error_set(GB_ENOMEM, "out of memory") : GB_OK;
    for (size_t i = 0; rc == GB_OK && i < n; i++) {
        gb_recording_channel(rec, i, &ch[i]);
        x[i] = ch[i].data;
    }
    if (rc == GB_OK)
        rc = check_audio_writable(ch, n, path);
    const int flac = major_of(path) == SF_FORMAT_FLAC;
    for (size_t i = 0; rc == GB_OK && i < n; i++) {
        double peak = 0.0;
        for (size_t k = 0; flac && k < ch[i].length; k++) {
            if (!isfinite(ch[i].data[k])) {
                rc = gb_error_set(GB_EINVAL, "cannot write '%s': FLAC cannot store channel '%s''s "
                                  "NaN/Inf at sample %zu (write WAV, which keeps them)", path, ch[i].name, k);
                break;
            }
            peak = fmax(peak, fabs(ch[i].data[k]));
        }
        /* a peak just below full scale: 24-bit PCM holds [-1, 1 - 2^-23] */
        scale[i] = flac && peak > 0.0 ? peak / (1.0 - 1.0 / 8388608.0) : 1.0;
    }
    audio_out *a = NULL;
    if (rc == GB_OK)
        rc = audio_begin(&a, path, opt, ch, n, scale);
    if (rc == GB_OK && (rc = audio_rows(a, ch[0].length, x)) != GB_OK)
        audio_out_free(a);
    else if (rc == GB_OK)
        rc = audio_finish(a);
    free(ch);
    free(x);
    free(scale);
    return rc;
}

/* ---- writing a block at a time (gb_recording_writer): WAV, W64, RF64, FLAC ----
 * WAV, W64 and RF64 take the rows as they come. FLAC's scale is each channel's peak,
 * known only at the end: its rows go to an unnamed scratch file beside the output (the
 * doubles interleaved, as they come) while each channel's peak is kept, and finish encodes
 * the file from the scratch file, a block at a time, with the scales write_sndfile would
 * have chosen (the same bytes). What it holds: a block; the scratch file is 8 N bytes a
 * channel on disk. */

typedef struct audio_rows_ctx {
    audio_out *a;           /* WAV, W64, RF64 */
    /* FLAC */
    char *path;
    gb_write_options opt;
    const gb_channel *ch;   /* the writer's, valid until finish */
    size_t n, rows;
    double *peak;
    FILE *spool;
    double *line;           /* [BLOCK_SAMPLES]: rows interleaved */
} audio_rows_ctx;

static void audio_rows_free(audio_rows_ctx *c)
{
    if (c == NULL)
        return;
    audio_out_free(c->a);
    if (c->spool != NULL)
        fclose(c->spool);
    free(c->peak);
    free(c->line);
    free(c->path);
    free(c);
}

static int audio_rows_begin(void **ctx, const char *path, const gb_write_options *opt, const gb_channel *ch,
                            size_t n)
{
    audio_rows_ctx *c = calloc(1, sizeof *c);
    if (c == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    int rc = GB_OK;
    if (major_of(path) != SF_FORMAT_FLAC) {
        rc = audio_begin(&c->a, path, opt, ch, n, NULL);
    } else if ((rc = check_audio_writable(ch, n, path)) == GB_OK) {
        /* refuse an output that cannot be created before the samples are made */
        gb_atomic_file *probe = gb_atomic_open(path);
        rc = probe == NULL ? gb_error_code() : GB_OK;
        gb_atomic_abort(probe);
        c->opt = *opt;
        c->ch = ch;
        c->n = n;
        if (rc == GB_OK && ((c->path = strdup(path)) == NULL || (c->peak = calloc(n, sizeof *c->peak)) == NULL ||
                            (c->line = malloc(BLOCK_SAMPLES * sizeof *c->line)) == NULL))
            rc = gb_error_set(GB_ENOMEM, "out of memory");
        if (rc == GB_OK && (c->spool = gb_io_unnamed_beside(path)) == NULL)
            rc = gb_error_set(GB_ECANTCREAT, "cannot create a scratch file beside '%s': %s", path,
                              strerror(errno));
    }
    if (rc != GB_OK) {
        audio_rows_free(c);
        return rc;
    }
    *ctx = c;
    return GB_OK;
}

static int audio_rows_rows(void *ctx, size_t first, size_t m, const double *const *x)
{
    audio_rows_ctx *c = ctx;
    if (c->a != NULL)
        return audio_rows(c->a, m, x);
    const size_t n = c->n, frames = BLOCK_SAMPLES / n ? BLOCK_SAMPLES / n : 1;
    for (size_t k0 = 0; k0 < m; k0 += frames) {
        const size_t f = m - k0 < frames ? m - k0 : frames;
        for (size_t k = 0; k < f; k++)
            for (size_t i = 0; i < n; i++) {
                const double v = x[i][k0 + k];
                if (!isfinite(v))
                    return gb_error_set(GB_EINVAL, "cannot write '%s': FLAC cannot store channel '%s''s "
                                        "NaN/Inf at sample %zu (write WAV, which keeps them)", c->path,
                                        c->ch[i].name, first + k0 + k);
                c->peak[i] = fmax(c->peak[i], fabs(v));
                c->line[k * n + i] = v;
            }
        if (fwrite(c->line, sizeof *c->line * n, f, c->spool) != f)
            return gb_error_set(GB_EIO, "cannot write a scratch file beside '%s': %s", c->path, strerror(errno));
    }
    c->rows += m;
    return GB_OK;
}

static int audio_rows_finish(void *ctx, const gb_recording *meta)
{
    (void)meta;   /* audio files carry no metadata */
    audio_rows_ctx *c = ctx;
    if (c->a != NULL) {
        int rc = audio_finish(c->a);
        c->a = NULL;
        audio_rows_free(c);
        return rc;
    }
    const size_t n = c->n, frames = BLOCK_SAMPLES / n ? BLOCK_SAMPLES / n : 1;
    double *scale = calloc(n, sizeof *scale);
    int rc = scale == NULL ? gb_error_set(GB_ENOMEM, "out of memory") : GB_OK;
    /* a peak just below full scale: 24-bit PCM holds [-1, 1 - 2^-23] (as write_sndfile) */
    for (size_t i = 0; rc == GB_OK && i < n; i++)
        scale[i] = c->peak[i] > 0.0 ? c->peak[i] / (1.0 - 1.0 / 8388608.0) : 1.0;
    if (rc == GB_OK && (fflush(c->spool) != 0 || fseeko(c->spool, 0, SEEK_SET) != 0))
        rc = gb_error_set(GB_EIO, "cannot read the scratch file beside '%s': %s", c->path, strerror(errno));
    audio_out *a = NULL;
    if (rc == GB_OK)
        rc = audio_begin(&a, c->path, &c->opt, c->ch, n, scale);
    for (size_t k0 = 0; rc == GB_OK && k0 < c->rows; k0 += frames) {
        const size_t f = c->rows - k0 < frames ? c->rows - k0 : frames;
        if (fread(a->block, sizeof *a->block * n, f, c->spool) != f) {
            rc = gb_error_set(GB_EIO, "cannot read the scratch file beside '%s'", c->path);
            break;
        }
        for (size_t k = 0; k < f * n; k++)
            a->block[k] /= a->scale[k % n];
        if (sf_writef_double(a->sf, a->block, (sf_count_t)f) != (sf_count_t)f)
            rc = gb_error_set(GB_EIO, "cannot write '%s': %s", a->path, sf_strerror(a->sf));
    }
    free(scale);
    if (rc == GB_OK)
        rc = audio_finish(a);
    else
        audio_out_free(a);
    audio_rows_free(c);
    return rc;
}

static void audio_rows_abort(void *ctx)
{
    audio_rows_free(ctx);
}

const gb_io_row_format gb_io_audio_rows = {
    .begin = audio_rows_begin,
    .rows = audio_rows_rows,
    .finish = audio_rows_finish,
    .abort = audio_rows_abort,
};

const gb_io_driver gb_io_driver_sndfile = {
    .name = "sndfile",
    .format = GB_FORMAT_SNDFILE,
    .what = "audio that libsndfile reads (WAV, RF64, W64, FLAC, ...)",
    .probe = probe_sndfile,
    .open = open_sndfile,
    .write = write_sndfile,
    .extensions = sndfile_extensions,
};
