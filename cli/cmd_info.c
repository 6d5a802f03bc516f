/* `gearbench info`: what a recording holds (docs/io.md) — format, channels with
 * their rate, length, ppr and simple statistics, metadata — and, with -o, a copy of
 * it in another format (HDF5 gearbench-recording or CSV). */
#include "cli.h"
#include "tach_cli.h"
#include "gearbench/output.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char description[] =
    "List a recording: its format, each channel (name, unit, sample rate, length,\n"
    "duration, ppr, min/max/mean/rms of the finite samples, count of NaN/Inf samples)\n"
    "and its metadata. REC is a gearbench-recording HDF5 file, a CSV file with a\n"
    "'time_s' header, a MATLAB MAT file (v4, v5, v7.3; docs/io.md \"MAT files\"),\n"
    "or any audio file libsndfile reads (WAV, RF64, W64, FLAC, ...);\n"
    "the format is detected from the content. Audio channels are named by the\n"
    "sidecar REC.channels (one line per channel: 'name unit scale [ppr]'), else\n"
    "ch0, ch1, ...\n";

static const char epilog[] =
    "output: --json prints one JSON document: {\"path\", \"format\", \"channels\": [{\"name\",\n"
    "\"unit\", \"sample_rate\", \"length\", \"duration_s\", \"ppr\", \"min\", \"max\", \"mean\",\n"
    "\"rms\", \"non_finite\"}], \"meta\": {...}}; with --from/--to also \"from_s\", \"to_s\"\n"
    "and per channel \"span_length\", the samples the statistics are over. With -o, the\n"
    "statistics and the copy are over --from/--to only (a cropped copy whose first\n"
    "sample is the one at or after S). -o FILE also writes the recording to FILE: .csv as\n"
    "CSV (needs one rate and length for all channels), .mat as MATLAB MAT, .tdms as NI\n"
    "TDMS, .uff/.unv/.uf as UFF dataset 58, .wav/.w64/.rf64/.flac as audio + sidecar,\n"
    "anything else as HDF5.\n"
    "\n"
    "examples:\n"
    "  gearbench info bench/1200rpm_4Nm.h5\n"
    "  gearbench info run.wav --names tach_worm,acc_worm_x --json\n"
    "  gearbench info run.wav -o run.h5 --float32\n"
    "\n"
    "exit codes: 0 ok, 64 bad option, 65 malformed recording, 66 missing or unknown\n"
    "input, 73 cannot create the output, 74 I/O error\n";

typedef struct info_args {
    const char *rec, *channels, *mat_version;
    int float32, uff_binary, have_deflate;
    cli_output out;
    long deflate;
    read_cli r;
} info_args;

static int deflate_given(void *base, const cli_option *o, const char *name, const char *arg)
{
    ((info_args *)base)->have_deflate = 1;
    return GB_OK;
}

static const cli_option options[] = {
    CLI_STRING("channels", 0, info_args, channels, "a,b", "load and list only these channels"),
    CLI_GROUP(info_args, out, cli_output_table, "", CLI_OUTPUT_JSON | CLI_OUTPUT_FILE),
    CLI_SECTION("converting (-o)"),
    CLI_FLAG("float32", 0, info_args, float32,
             "with -o to HDF5 or WAV/W64/RF64: store float32 (half the size); to MAT: single"),
    CLI_INT("deflate", 0, info_args, deflate, 0, 9, 0, "N",
            "with -o to HDF5: deflate level (default 4, 0 = none); to MAT v5/v7.3: 0 writes "
            "uncompressed, else compressed", .fn = deflate_given),
    CLI_STRING("mat-version", 0, info_args, mat_version, "V",
               "with -o to .mat: MAT 4, 5 (default, compressed) or 7.3 (HDF5-based); layout in "
               "docs/io.md, \"MAT files\""),
    CLI_FLAG("uff-binary", 0, info_args, uff_binary,
             "with -o to .uff/.unv: binary dataset 58b (exact doubles) instead of ASCII dataset 58 "
             "(13 significant digits)"),
    CLI_GROUP(info_args, r, read_cli_table, "", 0),
    CLI_END_OPTIONS
};
static const cli_positional positionals[] = {
    CLI_ARG("REC", info_args, rec, 0, "no recording given",
            "a recording: HDF5, CSV, MAT, TDMS, UFF 58 or audio (docs/io.md)"),
    CLI_END_ARGS
};

extern const gb_command gb_cmd_info;

typedef struct stats {
    double min, max, mean, rms;
    size_t non_finite;
    size_t span_length;   /* the samples the statistics are over */
} stats;

/* the statistics over --from/--to (all samples when no span is given) */
static const read_cli *g_span;
static int have_span(void)
{
    return g_span != NULL && (g_span->set & ((1u << RO_FROM) | (1u << RO_TO)));
}

static void span_range(const gb_channel *c, size_t *a, size_t *b)
{
    *a = 0;
    *b = c->length;
    if (have_span())
        read_cli_span(g_span, c->sample_rate, c->length, a, b);
}

/* ---- the statistics in one streaming pass ----
 * Over the finite samples; NaN statistics when there are none. The sums go in blocks
 * of BLOCK samples from the span's first (so the result does not depend on how the file
 * is read), each block's plain sum added to a compensated (Neumaier) running sum, so
 * that hours of samples lose no digits: within a few ulps of the exact mean. A sum of
 * squares that overflows (|x| > 1e154) is redone over x / max|x| in a second pass. */
enum { BLOCK = 4096, WINDOW = 16 * BLOCK };

typedef struct acc {
    size_t a, b, at;        /* the span [a, b), the next sample to take */
    size_t finite;
    double mn, mx;
    double s, cs, s2, cs2;  /* compensated sums of x and x^2 */
    size_t non_finite;
} acc;

static void neumaier(double *s, double *c, double v)
{
    double t = *s + v;
    if (fabs(*s) >= fabs(v))
        *c += (*s - t) + v;
    else
        *c += (v - t) + *s;
    *s = t;
}

static void acc_take(acc *q, const double *x, size_t n)
{
    for (size_t start = 0; start < n; start += BLOCK) {
        size_t end = start + BLOCK < n ? start + BLOCK : n;
        double bs = 0.0, bs2 = 0.0;
        for (size_t i = start; i < end; i++) {
            double v = x[i];
            if (!isfinite(v)) {
                q->non_finite++;
                continue;
            }
            if (v < q->mn) q->mn = v;
            if (v > q->mx) q->mx = v;
            q->finite++;
            bs += v;
            bs2 += v * v;
        }
        neumaier(&q->s, &q->cs, bs);
        neumaier(&q->s2, &q->cs2, bs2);
    }
}

/* the sums of x / scale (the overflow case): a second pass over channel i */
static int rescaled_sums(gb_recording_file *f, size_t i, acc *q, double *buf)
{
    double scale = fmax(fabs(q->mn), fabs(q->mx)), inv = 1.0 / scale;
    double s = 0.0, cs = 0.0, s2 = 0.0, cs2 = 0.0;
    for (size_t o = q->a; o < q->b; o += WINDOW) {
        size_t m = q->b - o < WINDOW ? q->b - o : WINDOW;
        if (gb_recording_file_read(f, i, o, buf, m) != GB_OK)
            return gb_error_code();
        for (size_t start = 0; start < m; start += BLOCK) {
            size_t end = start + BLOCK < m ? start + BLOCK : m;
            double bs = 0.0, bs2 = 0.0;
            for (size_t k = start; k < end; k++)
                if (isfinite(buf[k])) {
                    bs += buf[k] * inv;
                    bs2 += (buf[k] * inv) * (buf[k] * inv);
                }
            neumaier(&s, &cs, bs);
            neumaier(&s2, &cs2, bs2);
        }
    }
    q->s = scale * (s + cs);
    q->cs = 0.0;
    q->s2 = scale * scale * (s2 + cs2);   /* not finite; only mean and rms are taken */
    q->cs2 = 0.0;
    q->mn = scale * (s + cs) / (double)q->finite;          /* the mean */
    q->mx = scale * sqrt((s2 + cs2) / (double)q->finite);  /* the rms */
    return GB_OK;
}

/* Every channel's statistics, the channels walked side by side a window at a time (an
 * interleaved audio file is then read once). */
static int file_stats(gb_recording_file *f, stats *out)
{
    const size_t n = gb_recording_file_count(f);
    acc *q = calloc(n ? n : 1, sizeof *q);
    double *buf = malloc(WINDOW * sizeof *buf);
    if (q == NULL || buf == NULL) {
        free(q);
        free(buf);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    for (size_t i = 0; i < n; i++) {
        gb_channel c;
        gb_recording_file_channel(f, i, &c);
        span_range(&c, &q[i].a, &q[i].b);
        q[i].at = q[i].a;
        q[i].mn = INFINITY;
        q[i].mx = -INFINITY;
    }
    int rc = GB_OK, more = 1;
    while (rc == GB_OK && more) {
        more = 0;
        for (size_t i = 0; rc == GB_OK && i < n; i++) {
            if (q[i].at >= q[i].b)
                continue;
            size_t m = q[i].b - q[i].at < WINDOW ? q[i].b - q[i].at : WINDOW;
            rc = gb_recording_file_read(f, i, q[i].at, buf, m);
            if (rc == GB_OK)
                acc_take(&q[i], buf, m);
            q[i].at += m;
            more |= q[i].at < q[i].b;
        }
    }
    for (size_t i = 0; rc == GB_OK && i < n; i++) {
        stats *s = &out[i];
        s->non_finite = q[i].non_finite;
        s->span_length = q[i].b - q[i].a;
        if (q[i].finite == 0) {
            s->min = s->max = s->mean = s->rms = NAN;
            continue;
        }
        s->min = q[i].mn;
        s->max = q[i].mx;
        double sum = q[i].s + q[i].cs, sum2 = q[i].s2 + q[i].cs2;
        if (!isfinite(sum) || !isfinite(sum2)) {
            if ((rc = rescaled_sums(f, i, &q[i], buf)) != GB_OK)
                break;
            s->mean = q[i].mn;
            s->rms = q[i].mx;
            continue;
        }
        s->mean = sum / (double)q[i].finite;
        s->rms = sqrt(sum2 / (double)q[i].finite);
    }
    free(q);
    free(buf);
    return rc;
}

static json_t *json_number(double x)
{
    return isfinite(x) ? json_real(x) : json_null();
}

/* what info prints: the channels' headers and statistics, the metadata */
typedef struct view {
    const char *path;
    gb_format format;
    size_t n;
    gb_channel *ch;   /* [n] */
    stats *st;        /* [n] */
    gb_recording *meta;
} view;

static json_t *info_json(const view *v)
{
    json_t *doc = json_object(), *chans = json_array(), *meta = json_object();
    if (doc == NULL || chans == NULL || meta == NULL) {
        json_decref(doc); json_decref(chans); json_decref(meta);
        return NULL;
    }
    gb_json_set(doc, "path", gb_json_text(v->path));
    gb_json_set(doc, "format", gb_json_text(gb_format_name(v->format)));
    if (have_span()) {
        gb_json_set(doc, "from_s", json_real(g_span->from_s));
        gb_json_set(doc, "to_s", json_number(g_span->to_s));
    }
    for (size_t i = 0; i < v->n; i++) {
        const gb_channel c = v->ch[i];
        const stats s = v->st[i];
        json_t *o = json_object();
        if (o == NULL)
            break;
        gb_json_set(o, "name", gb_json_text(c.name));
        gb_json_set(o, "unit", gb_json_text(c.unit));
        gb_json_set(o, "sample_rate", json_real(c.sample_rate));
        gb_json_set(o, "length", json_integer((json_int_t)c.length));
        gb_json_set(o, "duration_s", json_real((double)c.length / c.sample_rate));
        gb_json_set(o, "ppr", json_integer(c.ppr));
        gb_json_set(o, "min", json_number(s.min));
        gb_json_set(o, "max", json_number(s.max));
        gb_json_set(o, "mean", json_number(s.mean));
        gb_json_set(o, "rms", json_number(s.rms));
        gb_json_set(o, "non_finite", json_integer((json_int_t)s.non_finite));
        if (have_span())
            gb_json_set(o, "span_length", json_integer((json_int_t)s.span_length));
        json_array_append_new(chans, o);
    }
    gb_json_set(doc, "channels", chans);
    const gb_recording *rec = v->meta;
    for (size_t i = 0; i < gb_recording_meta_count(rec); i++) {
        int is_number;
        const char *key = gb_recording_meta_key(rec, i, &is_number);
        if (is_number) {
            double x;
            gb_recording_get_meta_number(rec, key, &x);
            gb_json_set(meta, key, json_number(x));
        } else {
            const char *x;
            gb_recording_get_meta_string(rec, key, &x);
            gb_json_set(meta, key, gb_json_text(x));
        }
    }
    gb_json_set(doc, "meta", meta);
    return doc;
}

static void print_number(double x, int width)
{
    if (isnan(x))
        printf("  %*s", width, "-");
    else
        printf("  %*.6g", width, x);
}

static void info_text(const view *v)
{
    size_t n = v->n;
    printf("recording '%s' (%s): %zu channel%s\n", v->path, gb_format_name(v->format),
           n, n == 1 ? "" : "s");
    if (have_span())
        printf("statistics from %g s to %g s\n", g_span->from_s, g_span->to_s);
    int wname = 7, wunit = 4;
    for (size_t i = 0; i < n; i++) {
        int ln = (int)strlen(v->ch[i].name), lu = (int)strlen(v->ch[i].unit);
        if (ln > wname) wname = ln;
        if (lu > wunit) wunit = lu;
    }
    if (n > 0)
        printf("%-*s  %-*s  %12s  %10s  %10s  %5s  %12s  %12s  %12s  %12s  %10s\n", wname, "channel",
               wunit, "unit", "rate_Hz", "length", "duration_s", "ppr", "min", "max", "mean", "rms",
               "non_finite");
    for (size_t i = 0; i < n; i++) {
        const gb_channel c = v->ch[i];
        const stats s = v->st[i];
        printf("%-*s  %-*s  %12.6g  %10zu  %10.6g  %5d", wname, c.name, wunit,
               c.unit[0] ? c.unit : "-", c.sample_rate, c.length, (double)c.length / c.sample_rate, c.ppr);
        print_number(s.min, 12);
        print_number(s.max, 12);
        print_number(s.mean, 12);
        print_number(s.rms, 12);
        printf("  %10zu\n", s.non_finite);
    }
    const gb_recording *rec = v->meta;
    size_t nm = gb_recording_meta_count(rec);
    if (nm > 0)
        printf("meta:\n");
    for (size_t i = 0; i < nm; i++) {
        int is_number;
        const char *key = gb_recording_meta_key(rec, i, &is_number);
        if (is_number) {
            double x;
            gb_recording_get_meta_number(rec, key, &x);
            printf("  %s = %.17g\n", key, x);
        } else {
            const char *x;
            gb_recording_get_meta_string(rec, key, &x);
            printf("  %s = \"%s\"\n", key, x);
        }
    }
}

/* the span of every channel, with the channel's unit, ppr and the recording's meta */
static gb_recording *cropped(const gb_recording *rec)
{
    gb_recording *out = gb_recording_create();
    if (out == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    int rc = GB_OK;
    for (size_t i = 0; rc == GB_OK && i < gb_recording_count(rec); i++) {
        gb_channel c, part;
        gb_recording_channel(rec, i, &c);
        size_t a, b;
        span_range(&c, &a, &b);
        part = c;
        part.data = c.data + a;
        part.length = b - a;
        if (part.length == 0)
            rc = gb_error_set(GB_EDATA, "channel '%s' has no sample from %g s to %g s", c.name,
                              g_span->from_s, g_span->to_s);
        if (rc == GB_OK)
            rc = gb_recording_add(out, c.name, c.unit, c.sample_rate, part.data, part.length);
        if (rc == GB_OK && c.ppr > 0)
            rc = gb_recording_set_ppr(out, i, c.ppr);
    }
    if (rc == GB_OK)
        rc = gb_recording_meta_copy(out, rec);
    if (rc == GB_OK)
        rc = gb_recording_set_meta_number(out, "cropped_from_s", g_span->from_s);
    if (rc != GB_OK) {
        gb_recording_destroy(out);
        return NULL;
    }
    return out;
}

/* -o to HDF5, CSV or WAV: every channel (its span) appended a window at a time, the metadata
 * last; nothing is held whole. */
static int convert_streaming(gb_recording_file *f, const view *v, const char *output,
                             const gb_write_options *wo)
{
    gb_recording_writer *w = gb_recording_writer_create(output, wo);
    if (w == NULL)
        return gb_error_code();
    int rc = GB_OK;
    for (size_t i = 0; rc == GB_OK && i < v->n; i++) {
        const gb_channel *c = &v->ch[i];
        if (have_span() && v->st[i].span_length == 0)
            rc = gb_error_set(GB_EDATA, "channel '%s' has no sample from %g s to %g s", c->name,
                              g_span->from_s, g_span->to_s);
        if (rc == GB_OK)
            rc = gb_recording_writer_add(w, c->name, c->unit, c->sample_rate, c->ppr, v->st[i].span_length);
    }
    double *buf = rc == GB_OK ? malloc(WINDOW * sizeof *buf) : NULL;
    if (rc == GB_OK && buf == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    /* side by side, as the statistics: an interleaved file is read once */
    for (size_t o = 0, more = 1; rc == GB_OK && more; o += WINDOW) {
        more = 0;
        for (size_t i = 0; rc == GB_OK && i < v->n; i++) {
            size_t a, b;
            span_range(&v->ch[i], &a, &b);
            if (a + o >= b)
                continue;
            size_t m = b - (a + o) < WINDOW ? b - (a + o) : WINDOW;
            rc = gb_recording_file_read(f, i, a + o, buf, m);
            if (rc == GB_OK)
                rc = gb_recording_writer_append(w, i, buf, m);
            more |= a + o + m < b;
        }
    }
    free(buf);
    gb_recording *meta = NULL;
    if (rc == GB_OK && have_span()) {
        /* the meta of a cropped copy: the file's and where it was cut */
        meta = gb_recording_create();
        rc = meta == NULL ? gb_error_set(GB_ENOMEM, "out of memory") : gb_recording_file_meta(f, meta);
        if (rc == GB_OK)
            rc = gb_recording_set_meta_number(meta, "cropped_from_s", g_span->from_s);
    }
    if (rc != GB_OK) {
        gb_recording_destroy(meta);
        gb_recording_writer_abort(w);
        return rc;
    }
    rc = gb_recording_writer_finish(w, meta != NULL ? meta : v->meta);
    gb_recording_destroy(meta);
    return rc;
}

static int run_info(int argc, char **argv)
{
    info_args a = { .deflate = 4 };
    read_cli_init(&a.r);
    int rc = cli_parse(&gb_cmd_info, argc, argv, &a);
    if (rc != 0) {
        read_cli_free(&a.r);
        return rc < 0 ? 0 : rc;
    }
    static read_cli ro;
    read_cli_free(&ro);
    ro = a.r;
    g_span = &ro;
    const char *channels = a.channels, *output = a.out.path;
    int json = a.out.json, float32 = a.float32, have_deflate = a.have_deflate, uff_binary = a.uff_binary;
    int mat_version = 0;
    long deflate = a.deflate;
    if (a.mat_version != NULL) {
        if (strcmp(a.mat_version, "4") == 0 || strcmp(a.mat_version, "5") == 0)
            mat_version = a.mat_version[0] - '0';
        else if (strcmp(a.mat_version, "7.3") == 0 || strcmp(a.mat_version, "73") == 0)
            mat_version = 73;
        else
            return cli_usage("info", "--mat-version '%s' is not 4, 5 or 7.3", a.mat_version);
    }
    if ((float32 || have_deflate) && output == NULL)
        return cli_usage("info", "--float32 and --deflate need -o");
    const gb_format out_format = output != NULL ? cli_output_format(output) : GB_FORMAT_AUTO;
    if (have_deflate && out_format != GB_FORMAT_HDF5 && out_format != GB_FORMAT_MAT)
        return cli_usage("info", "--deflate applies to HDF5 and MAT output, not %s ('%s')",
                         gb_format_name(out_format), output);
    if (float32 && out_format != GB_FORMAT_HDF5 && out_format != GB_FORMAT_SNDFILE &&
        out_format != GB_FORMAT_MAT)
        return cli_usage("info", "--float32 applies to HDF5, MAT and WAV/W64/RF64 output, not %s ('%s')",
                         gb_format_name(out_format), output);
    if (uff_binary && (output == NULL || cli_output_format(output) != GB_FORMAT_UFF58))
        return cli_usage("info", "--uff-binary needs -o OUT.uff (or .unv, .uf)");
    if (mat_version != 0 && (output == NULL || cli_output_format(output) != GB_FORMAT_MAT))
        return cli_usage("info", "--mat-version needs -o OUT.mat");
    if ((rc = read_cli_check("info", &ro)) != 0)
        return rc;
    const char *path = a.rec;

    char **list = NULL;
    size_t n_list = 0;
    if (channels != NULL && cli_split_list("--channels", channels, &list, &n_list) != GB_OK)
        return cli_usage("info", "%s", gb_error_message());
    gb_read_options o;
    read_cli_to_options(&ro, &o);
    o.channels = (const char *const *)list;
    o.n_channels = n_list;
    gb_recording_file *f = gb_recording_file_open(path, &o);
    if (f == NULL) {
        rc = cli_fail("info", gb_error_code(), NULL);
        cli_free_list(list);
        return rc;
    }
    view v = { .path = path, .format = gb_recording_file_format(f), .n = gb_recording_file_count(f) };
    v.ch = calloc(v.n ? v.n : 1, sizeof *v.ch);
    v.st = calloc(v.n ? v.n : 1, sizeof *v.st);
    v.meta = gb_recording_create();
    int reported = 0;
    int lr = v.ch == NULL || v.st == NULL || v.meta == NULL ? gb_error_set(GB_ENOMEM, "out of memory") : GB_OK;
    for (size_t i = 0; lr == GB_OK && i < v.n; i++)
        lr = gb_recording_file_channel(f, i, &v.ch[i]);
    if (lr == GB_OK)
        lr = gb_recording_file_meta(f, v.meta);
    if (lr == GB_OK)
        lr = file_stats(f, v.st);
    if (lr == GB_OK && output != NULL) {
        gb_write_options wo = { .format = cli_output_format(output), .float32 = float32,
                                .deflate_level = (int)deflate, .uff_binary = uff_binary,
                                .mat_version = mat_version };
        if (cli_output_streams(output, wo.format)) {
            lr = convert_streaming(f, &v, output, &wo);
        } else {
            /* the other writers take a whole recording */
            int ec = 0;
            gb_recording *rec = read_cli_read("info", &ro, path, (const char *const *)list, n_list, &ec);
            gb_recording *part = rec != NULL && have_span() ? cropped(rec) : NULL;
            if (rec == NULL || (have_span() && part == NULL) ||
                gb_recording_write(part != NULL ? part : rec, output, &wo) != GB_OK)
                lr = gb_error_code() != GB_OK ? gb_error_code() : GB_EIO;
            if (rec == NULL)
                reported = ec;   /* read_cli_read printed the error */
            gb_recording_destroy(part);
            gb_recording_destroy(rec);
        }
    }
    cli_free_list(list);
    if (reported != 0) {
        rc = reported;
    } else if (lr != GB_OK) {
        rc = cli_fail("info", lr, NULL);
    } else if (json) {
        rc = cli_print_json("info", info_json(&v));
    } else {
        info_text(&v);
        rc = cli_finish_stdout("info");
    }
    free(v.ch);
    free(v.st);
    gb_recording_destroy(v.meta);
    gb_recording_file_close(f);
    read_cli_free(&ro);
    return rc;
}

const gb_command gb_cmd_info = {
    .name = "info", .summary = "list a recording's channels and metadata, or convert it",
    .synopsis = "REC [--channels a,b] [--from S] [--to S] [--json] [recording options]\n"
                "REC -o OUT.h5|OUT.csv|OUT.wav|... [--float32] [--deflate N]\n"
                "REC -o OUT.mat [--mat-version 4|5|7.3] | -o OUT.uff [--uff-binary]",
    .description = description, .options = options, .positionals = positionals, .epilog = epilog,
    .run = run_info };
