/* The self-contained HTML report of a validation campaign or a parameter sweep
 * (docs/report.md): one page, inline SVG charts and one <style> block, no script and no
 * network reference, laid out for a 1280 px screen and for A4 print. The page is built
 * in call order into a buffer; every call either appends whole elements or leaves the
 * page as it was. */
#include "report_internal.h"
#include "gearbench/error.h"
#include "gearbench/output.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEFAULT_W 960
#define DEFAULT_H 400

typedef struct toc_entry {
    char *id;
    char *text;
    int level;   /* 2 or 3 */
} toc_entry;

struct gb_report {
    char *title, *subtitle, *tool, *date;
    gb_buf body;
    toc_entry *toc;
    size_t ntoc, toc_cap;
    char **ids;
    size_t nids, ids_cap;
    int in_facts;
    int in_table;
    size_t table_cols;
    int in_grid;
    size_t grid_cols, grid_cells;
    char *grid_caption;
    int cell_w, cell_h;
    size_t nfig, ntab, nchart, ntable;
};

/* What a call may have to undo when it fails part way. */
typedef struct op {
    size_t len;
    int in_facts;
} op;

static op op_begin(gb_report *r)
{
    op o = { r->body.len, r->in_facts };
    return o;
}

static int op_end(gb_report *r, op o, int rc)
{
    if (rc == GB_OK && r->body.status != GB_OK)
        rc = r->body.status;
    if (rc != GB_OK) {
        r->body.status = GB_OK;
        r->body.len = o.len;
        if (r->body.data != NULL)
            r->body.data[o.len] = '\0';
        r->in_facts = o.in_facts;
    }
    return rc;
}

static int check_report(const gb_report *r)
{
    if (r == NULL)
        return gb_error_set(GB_EINVAL, "no report");
    return GB_OK;
}

/* Free-flowing content is not allowed inside an open table or grid. */
static int check_flow(const gb_report *r, const char *what)
{
    if (check_report(r) != GB_OK)
        return GB_EINVAL;
    if (r->in_table)
        return gb_error_set(GB_EINVAL, "cannot add %s inside an open table", what);
    if (r->in_grid)
        return gb_error_set(GB_EINVAL, "cannot add %s inside an open chart grid", what);
    return GB_OK;
}

static void close_facts(gb_report *r)
{
    if (r->in_facts) {
        gb_buf_append(&r->body, "</dl>\n");
        r->in_facts = 0;
    }
}

static int id_used(const gb_report *r, const char *id)
{
    for (size_t i = 0; i < r->nids; i++)
        if (strcmp(r->ids[i], id) == 0)
            return 1;
    return 0;
}

static int check_new_id(const gb_report *r, const char *id, const char *what)
{
    if (!gbr_valid_id(id))
        return gb_error_set(GB_EINVAL, "bad %s id '%s': use 1 to 64 of A-Z a-z 0-9 _ -", what,
                            id ? id : "(null)");
    if (id_used(r, id))
        return gb_error_set(GB_EINVAL, "%s id '%s' is already used on this page", what, id);
    return GB_OK;
}

static int register_id(gb_report *r, const char *id)
{
    if (r->nids == r->ids_cap) {
        size_t cap = r->ids_cap ? 2 * r->ids_cap : 16;
        char **p = gbr_realloc(r->ids, cap * sizeof *p);
        if (p == NULL)
            return GB_ENOMEM;
        r->ids = p;
        r->ids_cap = cap;
    }
    char *copy = gbr_strdup(id);
    if (copy == NULL)
        return GB_ENOMEM;
    r->ids[r->nids++] = copy;
    return GB_OK;
}

/* "<prefix>-N" with the first N (from *counter + 1) not used on the page. */
static void auto_id(const gb_report *r, const char *prefix, size_t *counter, char *out, size_t cap)
{
    do {
        (*counter)++;
        snprintf(out, cap, "%s-%zu", prefix, *counter);
    } while (id_used(r, out));
}

gb_report *gb_report_create(const char *title)
{
    if (title == NULL || title[0] == '\0') {
        gb_error_set(GB_EINVAL, "a report needs a title");
        return NULL;
    }
    gb_report *r = gbr_calloc(1, sizeof *r);
    if (r == NULL)
        return NULL;
    gb_buf_init(&r->body);
    if ((r->title = gbr_strdup(title)) == NULL) {
        free(r);
        return NULL;
    }
    return r;
}

void gb_report_destroy(gb_report *r)
{
    if (r == NULL)
        return;
    for (size_t i = 0; i < r->ntoc; i++) {
        free(r->toc[i].id);
        free(r->toc[i].text);
    }
    free(r->toc);
    for (size_t i = 0; i < r->nids; i++)
        free(r->ids[i]);
    free(r->ids);
    gb_buf_free(&r->body);
    free(r->title);
    free(r->subtitle);
    free(r->tool);
    free(r->date);
    free(r->grid_caption);
    free(r);
}

static int replace_text(char **dst, const char *src)
{
    char *copy = NULL;
    if (src != NULL && src[0] != '\0' && (copy = gbr_strdup(src)) == NULL)
        return GB_ENOMEM;
    free(*dst);
    *dst = copy;
    return GB_OK;
}

int gb_report_set_subtitle(gb_report *r, const char *text)
{
    if (check_report(r) != GB_OK)
        return GB_EINVAL;
    return replace_text(&r->subtitle, text);
}

int gb_report_set_footer(gb_report *r, const char *tool_version, const char *date)
{
    if (check_report(r) != GB_OK)
        return GB_EINVAL;
    char *tool = NULL, *day = NULL;
    if ((tool_version != NULL && tool_version[0] && (tool = gbr_strdup(tool_version)) == NULL)
        || (date != NULL && date[0] && (day = gbr_strdup(date)) == NULL)) {
        free(tool);
        return GB_ENOMEM;
    }
    free(r->tool);
    free(r->date);
    r->tool = tool;
    r->date = day;
    return GB_OK;
}

static int add_heading(gb_report *r, const char *id, const char *heading, int level)
{
    if (check_flow(r, "a heading") != GB_OK)
        return GB_EINVAL;
    if (heading == NULL || heading[0] == '\0')
        return gb_error_set(GB_EINVAL, "empty heading");
    if ((level == 2 || id != NULL) && check_new_id(r, id, "section") != GB_OK)
        return GB_EINVAL;
    if (r->ntoc == r->toc_cap && id != NULL) {
        size_t cap = r->toc_cap ? 2 * r->toc_cap : 16;
        toc_entry *t = gbr_realloc(r->toc, cap * sizeof *t);
        if (t == NULL)
            return GB_ENOMEM;
        r->toc = t;
        r->toc_cap = cap;
    }
    op o = op_begin(r);
    close_facts(r);
    gb_buf_printf(&r->body, "<h%d", level);
    if (id != NULL)
        gb_buf_printf(&r->body, " id=\"%s\"", id);
    gb_buf_append(&r->body, ">");
    gb_buf_append_html(&r->body, heading);
    gb_buf_printf(&r->body, "</h%d>\n", level);
    int rc = op_end(r, o, GB_OK);
    if (rc != GB_OK || id == NULL)
        return rc;
    toc_entry e = { gbr_strdup(id), gbr_strdup(heading), level };
    if (e.id == NULL || e.text == NULL || register_id(r, id) != GB_OK) {
        free(e.id);
        free(e.text);
        return op_end(r, o, GB_ENOMEM);
    }
    r->toc[r->ntoc++] = e;
    return GB_OK;
}

int gb_report_section(gb_report *r, const char *id, const char *heading)
{
    return add_heading(r, id, heading, 2);
}

int gb_report_subsection(gb_report *r, const char *id, const char *heading)
{
    return add_heading(r, id, heading, 3);
}

int gb_report_paragraph(gb_report *r, const char *text)
{
    if (check_flow(r, "a paragraph") != GB_OK)
        return GB_EINVAL;
    if (text == NULL)
        return gb_error_set(GB_EINVAL, "no paragraph text");
    op o = op_begin(r);
    close_facts(r);
    gb_buf_append(&r->body, "<p>");
    gb_buf_append_html(&r->body, text);
    gb_buf_append(&r->body, "</p>\n");
    return op_end(r, o, GB_OK);
}

int gb_report_note(gb_report *r, const char *level, const char *text)
{
    static const char *const levels[4] = { "info", "pass", "warn", "fail" };
    static const char *const lead[4] = { "Note", "Pass", "Warning", "Fail" };
    if (check_flow(r, "a note") != GB_OK)
        return GB_EINVAL;
    int k = -1;
    for (int i = 0; i < 4; i++)
        if (level != NULL && strcmp(level, levels[i]) == 0)
            k = i;
    if (k < 0)
        return gb_error_set(GB_EINVAL, "note level '%s' is not info, pass, warn or fail",
                            level ? level : "(null)");
    if (text == NULL)
        return gb_error_set(GB_EINVAL, "no note text");
    op o = op_begin(r);
    close_facts(r);
    gb_buf_printf(&r->body, "<div class=\"gb-note gb-note-%s\" role=\"note\"><strong>%s.</strong> ",
                  levels[k], lead[k]);
    gb_buf_append_html(&r->body, text);
    gb_buf_append(&r->body, "</div>\n");
    return op_end(r, o, GB_OK);
}

int gb_report_fact(gb_report *r, const char *key, const char *value)
{
    if (check_flow(r, "a fact") != GB_OK)
        return GB_EINVAL;
    if (key == NULL || key[0] == '\0')
        return gb_error_set(GB_EINVAL, "a fact needs a key");
    op o = op_begin(r);
    if (!r->in_facts) {
        gb_buf_append(&r->body, "<dl class=\"gb-facts\">\n");
        r->in_facts = 1;
    }
    gb_buf_append(&r->body, "<dt>");
    gb_buf_append_html(&r->body, key);
    gb_buf_append(&r->body, "</dt><dd>");
    gb_buf_append_html(&r->body, value ? value : "");
    gb_buf_append(&r->body, "</dd>\n");
    return op_end(r, o, GB_OK);
}

int gb_report_add_chart_sized(gb_report *r, gb_chart *chart, const char *caption,
                              int width, int height)
{
    int rc = GB_OK;
    char autoid[32];
    const char *id;
    op o;
    if (check_report(r) != GB_OK || chart == NULL) {
        rc = gb_error_set(GB_EINVAL, chart == NULL ? "no chart" : "no report");
        goto out;
    }
    if (r->in_table) {
        rc = gb_error_set(GB_EINVAL, "cannot add a chart inside an open table");
        goto out;
    }
    id = gb_chart_id(chart);
    if (id != NULL) {
        if ((rc = check_new_id(r, id, "chart")) != GB_OK)
            goto out;
    } else {
        size_t counter = r->nchart;
        auto_id(r, "chart", &counter, autoid, sizeof autoid);
        if ((rc = gb_chart_set_id(chart, autoid)) != GB_OK)
            goto out;
        id = gb_chart_id(chart);
    }
    if (r->in_grid) {
        width = r->cell_w;
        height = r->cell_h;
    }
    o = op_begin(r);
    close_facts(r);
    gb_buf_printf(&r->body, "<figure class=\"%s\" id=\"%s\">", r->in_grid ? "gb-cell" : "gb-figure", id);
    if ((rc = gb_chart_render_svg(chart, width, height, &r->body)) != GB_OK) {
        op_end(r, o, rc);
        goto out;
    }
    if (caption != NULL && caption[0] != '\0') {
        gb_buf_append(&r->body, "<figcaption>");
        if (!r->in_grid)
            gb_buf_printf(&r->body, "<span class=\"gb-fignum\">Figure %zu.</span> ", r->nfig + 1);
        gb_buf_append_html(&r->body, caption);
        gb_buf_append(&r->body, "</figcaption>");
    }
    gb_buf_append(&r->body, "</figure>\n");
    if ((rc = op_end(r, o, GB_OK)) != GB_OK)
        goto out;
    if ((rc = register_id(r, id)) != GB_OK) {
        op_end(r, o, rc);
        goto out;
    }
    r->nchart++;
    if (r->in_grid)
        r->grid_cells++;
    else if (caption != NULL && caption[0] != '\0')
        r->nfig++;
out:
    gb_chart_destroy(chart);
    return rc;
}

int gb_report_add_chart(gb_report *r, gb_chart *chart, const char *caption)
{
    return gb_report_add_chart_sized(r, chart, caption, DEFAULT_W, DEFAULT_H);
}

int gb_report_grid_begin(gb_report *r, const char *id, size_t columns, int cell_width,
                         int cell_height, const char *caption)
{
    if (check_flow(r, "a chart grid") != GB_OK)
        return GB_EINVAL;
    if (columns < 1 || columns > 6)
        return gb_error_set(GB_EINVAL, "a chart grid has 1 to 6 columns, not %zu", columns);
    if (cell_width == 0 && cell_height == 0) {
        cell_width = (int)(DEFAULT_W / columns);
        if (cell_width < 240)
            cell_width = 240;
        cell_height = cell_width * 3 / 4;
    }
    if (cell_width < 160 || cell_width > 4000 || cell_height < 120 || cell_height > 4000)
        return gb_error_set(GB_EINVAL, "grid cell size %d x %d is not within 160..4000 x 120..4000",
                            cell_width, cell_height);
    if (id != NULL && check_new_id(r, id, "grid") != GB_OK)
        return GB_EINVAL;
    op o = op_begin(r);
    close_facts(r);
    gb_buf_append(&r->body, "<figure class=\"gb-grid\"");
    if (id != NULL)
        gb_buf_printf(&r->body, " id=\"%s\"", id);
    gb_buf_printf(&r->body, "><div class=\"gb-grid-cells gb-cols-%zu\">\n", columns);
    int rc = op_end(r, o, GB_OK);
    if (rc != GB_OK)
        return rc;
    if (id != NULL && (rc = register_id(r, id)) != GB_OK)
        return op_end(r, o, rc);
    /* the caption follows the cells: keep it until grid_end */
    char *cap = NULL;
    if (caption != NULL && caption[0] != '\0' && (cap = gbr_strdup(caption)) == NULL) {
        if (id != NULL)
            free(r->ids[--r->nids]);
        return op_end(r, o, GB_ENOMEM);
    }
    r->in_grid = 1;
    r->grid_cols = columns;
    r->grid_cells = 0;
    r->cell_w = cell_width;
    r->cell_h = cell_height;
    free(r->grid_caption);
    r->grid_caption = cap;
    return GB_OK;
}

int gb_report_grid_end(gb_report *r)
{
    if (check_report(r) != GB_OK)
        return GB_EINVAL;
    if (!r->in_grid)
        return gb_error_set(GB_EINVAL, "no chart grid is open");
    op o = op_begin(r);
    gb_buf_append(&r->body, "</div>");
    if (r->grid_caption != NULL) {
        gb_buf_printf(&r->body, "<figcaption><span class=\"gb-fignum\">Figure %zu.</span> ", r->nfig + 1);
        gb_buf_append_html(&r->body, r->grid_caption);
        gb_buf_append(&r->body, "</figcaption>");
    }
    gb_buf_append(&r->body, "</figure>\n");
    int rc = op_end(r, o, GB_OK);
    if (rc != GB_OK)
        return rc;
    if (r->grid_caption != NULL)
        r->nfig++;
    free(r->grid_caption);
    r->grid_caption = NULL;
    r->in_grid = 0;
    return GB_OK;
}

/* Header text, escaped, with a line-break opportunity (<wbr>) after each '.' and '_' of
 * a long word, so that a parameter key (operation.gear_torque_Nm) does not widen its
 * column to the whole key. */
static void append_breakable(gb_buf *b, const char *s)
{
    const char *p = s;
    for (const char *q = s; *q; q++) {
        if ((*q == '.' || *q == '_') && q[1] != '\0' && q[1] != ' ') {
            char piece[512];
            size_t n = (size_t)(q + 1 - p);
            while (n > 0) {
                size_t k = n < sizeof piece - 1 ? n : sizeof piece - 1;
                memcpy(piece, p, k);
                piece[k] = '\0';
                gb_buf_append_html(b, piece);
                p += k;
                n -= k;
            }
            gb_buf_append(b, "<wbr>");
        }
    }
    gb_buf_append_html(b, p);
}

int gb_report_table_begin(gb_report *r, const char *id, const char *caption,
                          const char *const *headers, size_t n_columns)
{
    if (check_flow(r, "a table") != GB_OK)
        return GB_EINVAL;
    if (n_columns < 1 || n_columns > 64 || headers == NULL)
        return gb_error_set(GB_EINVAL, "a table has 1 to 64 column headers, not %zu", n_columns);
    char autoid[32];
    if (id != NULL) {
        if (check_new_id(r, id, "table") != GB_OK)
            return GB_EINVAL;
    } else {
        size_t counter = r->ntable;
        auto_id(r, "table", &counter, autoid, sizeof autoid);
        id = autoid;
    }
    op o = op_begin(r);
    close_facts(r);
    /* ten columns or more: a compact setting, so that wide tables fit the page */
    gb_buf_printf(&r->body, "<div class=\"gb-table-wrap\"><table class=\"gb-table%s\" id=\"%s\" data-table=\"%s\">",
                  n_columns >= 10 ? " gb-wide" : "",
                  id, id);
    if (caption != NULL && caption[0] != '\0') {
        gb_buf_printf(&r->body, "<caption><span class=\"gb-fignum\">Table %zu.</span> ", r->ntab + 1);
        gb_buf_append_html(&r->body, caption);
        gb_buf_append(&r->body, "</caption>");
    }
    gb_buf_append(&r->body, "\n<thead><tr>");
    for (size_t i = 0; i < n_columns; i++) {
        gb_buf_append(&r->body, "<th scope=\"col\">");
        append_breakable(&r->body, headers[i] ? headers[i] : "");
        gb_buf_append(&r->body, "</th>");
    }
    gb_buf_append(&r->body, "</tr></thead>\n<tbody>\n");
    int rc = op_end(r, o, GB_OK);
    if (rc != GB_OK)
        return rc;
    if ((rc = register_id(r, id)) != GB_OK)
        return op_end(r, o, rc);
    r->ntable++;
    if (caption != NULL && caption[0] != '\0')
        r->ntab++;
    r->in_table = 1;
    r->table_cols = n_columns;
    return GB_OK;
}

/* Parse a cell's class list into flags; GB_EINVAL for an unknown word. */
enum { CL_PASS = 1, CL_FAIL = 2, CL_WARN = 4, CL_NUM = 8, CL_MUTED = 16 };

static int parse_classes(const char *s, unsigned *flags)
{
    static const char *const words[5] = { "pass", "fail", "warn", "num", "muted" };
    *flags = 0;
    if (s == NULL)
        return GB_OK;
    const char *p = s;
    while (*p) {
        while (*p == ' ')
            p++;
        if (*p == '\0')
            break;
        const char *q = p;
        while (*q && *q != ' ')
            q++;
        size_t len = (size_t)(q - p);
        int found = 0;
        for (int i = 0; i < 5; i++)
            if (strlen(words[i]) == len && strncmp(words[i], p, len) == 0) {
                *flags |= 1u << i;
                found = 1;
            }
        if (!found)
            return gb_error_set(GB_EINVAL, "cell class '%.*s' is not pass, fail, warn, num or muted",
                                (int)len, p);
        p = q;
    }
    if (!!(*flags & CL_PASS) + !!(*flags & CL_FAIL) + !!(*flags & CL_WARN) > 1)
        return gb_error_set(GB_EINVAL, "cell class '%s' mixes pass, fail and warn", s);
    return GB_OK;
}

int gb_report_table_row(gb_report *r, const char *const *cells, const char *const *classes)
{
    if (check_report(r) != GB_OK)
        return GB_EINVAL;
    if (!r->in_table)
        return gb_error_set(GB_EINVAL, "no table is open");
    if (cells == NULL)
        return gb_error_set(GB_EINVAL, "a table row needs its cells");
    unsigned flags[64];
    for (size_t i = 0; i < r->table_cols; i++)
        if (parse_classes(classes ? classes[i] : NULL, &flags[i]) != GB_OK)
            return GB_EINVAL;
    op o = op_begin(r);
    gb_buf_append(&r->body, "<tr>");
    for (size_t i = 0; i < r->table_cols; i++) {
        unsigned f = flags[i];
        const char *text = cells[i] ? cells[i] : "";
        gb_buf_append(&r->body, "<td");
        if (f) {
            const char *sep = "";
            gb_buf_append(&r->body, " class=\"");
            static const char *const words[5] = { "pass", "fail", "warn", "num", "muted" };
            for (int k = 0; k < 5; k++)
                if (f & (1u << k)) {
                    gb_buf_printf(&r->body, "%s%s", sep, words[k]);
                    sep = " ";
                }
            gb_buf_append(&r->body, "\"");
        }
        gb_buf_append(&r->body, ">");
        if (f & (CL_PASS | CL_FAIL | CL_WARN)) {
            /* a sign as well as a colour, so that the verdict survives black-and-white print */
            const char *sign = f & CL_PASS ? "\xE2\x9C\x93" : f & CL_FAIL ? "\xE2\x9C\x97" : "\xE2\x9A\xA0";
            const char *word = f & CL_PASS ? "pass" : f & CL_FAIL ? "fail" : "warn";
            gb_buf_printf(&r->body, "<span class=\"gb-badge\"><span aria-hidden=\"true\">%s</span> ", sign);
            gb_buf_append_html(&r->body, text[0] ? text : word);
            gb_buf_append(&r->body, "</span>");
        } else {
            gb_buf_append_html(&r->body, text);
        }
        gb_buf_append(&r->body, "</td>");
    }
    gb_buf_append(&r->body, "</tr>\n");
    return op_end(r, o, GB_OK);
}

int gb_report_table_end(gb_report *r)
{
    if (check_report(r) != GB_OK)
        return GB_EINVAL;
    if (!r->in_table)
        return gb_error_set(GB_EINVAL, "no table is open");
    op o = op_begin(r);
    gb_buf_append(&r->body, "</tbody></table></div>\n");
    int rc = op_end(r, o, GB_OK);
    if (rc == GB_OK)
        r->in_table = 0;
    return rc;
}

/* One <style> block: a clear hierarchy on screen, A4 on paper. */
static const char css[] =
    ":root{--ink:#1b1f24;--muted:#5d6570;--rule:#d8dce2;--panel:#f5f7fa;--accent:#0b5cad;"
    "--pass:#176d34;--pass-bg:#e5f3e9;--pass-line:#9fd1ae;--fail:#a8201a;--fail-bg:#fbe7e5;"
    "--fail-line:#efaaa4;--warn:#7a4d00;--warn-bg:#fdf1d3;--warn-line:#ebc97a;--info:#1a5fb4;"
    "--info-bg:#e8f0fc}\n"
    "*{box-sizing:border-box}\n"
    "html{-webkit-text-size-adjust:100%}\n"
    "body{margin:0;background:#e9ecf0;color:var(--ink);"
    "font:15px/1.55 \"DejaVu Sans\",\"Liberation Sans\",Arial,Helvetica,sans-serif}\n"
    ".gb-page{max-width:1120px;margin:28px auto;background:#fff;padding:40px 56px 30px;"
    "border-radius:6px;box-shadow:0 1px 3px rgba(0,0,0,.08),0 10px 30px rgba(0,0,0,.06)}\n"
    ".gb-header{border-bottom:3px solid var(--ink);padding-bottom:14px;margin-bottom:24px}\n"
    ".gb-kicker{margin:0 0 4px;font-size:12px;letter-spacing:.12em;text-transform:uppercase;color:var(--muted)}\n"
    "h1{font-size:29px;line-height:1.2;margin:0 0 6px;letter-spacing:-.01em}\n"
    ".gb-subtitle{margin:0;color:var(--muted);font-size:15px}\n"
    "h2{font-size:21px;line-height:1.3;margin:38px 0 12px;padding-top:14px;border-top:1px solid var(--rule)}\n"
    "h3{font-size:16.5px;line-height:1.3;margin:26px 0 8px}\n"
    "p{margin:0 0 12px;max-width:80ch}\n"
    "a{color:var(--accent)}\n"
    ".gb-toc{background:var(--panel);border:1px solid var(--rule);border-radius:5px;padding:14px 22px 12px;margin:0 0 26px}\n"
    ".gb-toc-title{margin:0 0 6px;font-size:12px;font-weight:700;letter-spacing:.12em;text-transform:uppercase;color:var(--muted)}\n"
    ".gb-toc ol{margin:0;padding-left:22px}\n"
    ".gb-toc>ol{columns:2;column-gap:48px}\n"
    ".gb-toc li{break-inside:avoid}\n"
    ".gb-toc ol ol{padding-left:18px;font-size:14px}\n"
    ".gb-toc a{text-decoration:none}\n"
    ".gb-toc a:hover{text-decoration:underline}\n"
    "figure{margin:16px 0 26px}\n"
    /* a figure keeps its drawn size (shrinking on narrow screens); a grid cell fills its column */
    ".gb-figure svg.gb-chart{display:block;max-width:100%;height:auto;margin:0 auto}\n"
    ".gb-cell svg.gb-chart{display:block;width:100%;height:auto}\n"
    "figcaption{font-size:13.5px;line-height:1.45;color:#333;margin-top:6px}\n"
    ".gb-fignum{font-weight:700;color:var(--ink)}\n"
    ".gb-grid-cells{display:grid;gap:12px 16px}\n"
    ".gb-cols-1{grid-template-columns:minmax(0,1fr)}\n"
    ".gb-cols-2{grid-template-columns:repeat(2,minmax(0,1fr))}\n"
    ".gb-cols-3{grid-template-columns:repeat(3,minmax(0,1fr))}\n"
    ".gb-cols-4{grid-template-columns:repeat(4,minmax(0,1fr))}\n"
    ".gb-cols-5{grid-template-columns:repeat(5,minmax(0,1fr))}\n"
    ".gb-cols-6{grid-template-columns:repeat(6,minmax(0,1fr))}\n"
    ".gb-cell{margin:0;border:1px solid #e6e9ed;border-radius:4px;padding:4px 4px 2px}\n"
    ".gb-cell figcaption{text-align:center;font-size:12.5px;margin:0 0 2px}\n"
    ".gb-grid>figcaption{margin-top:10px}\n"
    ".gb-table-wrap{overflow-x:auto;margin:10px 0 26px}\n"
    "table.gb-table{border-collapse:collapse;width:100%;font-size:14px}\n"
    ".gb-table caption{caption-side:top;text-align:left;font-size:13.5px;color:#333;padding-bottom:6px}\n"
    ".gb-table th{text-align:left;font-weight:700;font-size:13px;border-bottom:2px solid var(--ink);"
    "padding:6px 8px;vertical-align:bottom}\n"
    ".gb-table td{padding:5px 8px;border-bottom:1px solid var(--rule);vertical-align:top}\n"
    ".gb-table tbody tr:nth-child(even){background:#f9fafb}\n"
    ".gb-table td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}\n"
    ".gb-table td.muted{color:var(--muted)}\n"
    "table.gb-wide{font-size:13px}\n"
    ".gb-wide th{font-size:12px;padding:5px 5px}\n"
    ".gb-wide td{padding:4px 5px}\n"
    ".gb-badge{display:inline-block;padding:0 9px;border:1px solid;border-radius:999px;font-size:12.5px;"
    "font-weight:700;line-height:1.6;white-space:nowrap}\n"
    "td.pass .gb-badge{color:var(--pass);background:var(--pass-bg);border-color:var(--pass-line)}\n"
    "td.fail .gb-badge{color:var(--fail);background:var(--fail-bg);border-color:var(--fail-line)}\n"
    "td.warn .gb-badge{color:var(--warn);background:var(--warn-bg);border-color:var(--warn-line)}\n"
    ".gb-facts{display:grid;grid-template-columns:max-content 1fr;gap:3px 28px;margin:8px 0 22px;font-size:14.5px}\n"
    ".gb-facts dt{color:var(--muted)}\n"
    ".gb-facts dd{margin:0;font-weight:600}\n"
    ".gb-note{border:1px solid;border-left-width:5px;border-radius:4px;padding:9px 14px;margin:12px 0 18px;font-size:14.5px}\n"
    ".gb-note-info{color:#123c70;background:var(--info-bg);border-color:#b5cbef;border-left-color:var(--info)}\n"
    ".gb-note-pass{color:#0f4a24;background:var(--pass-bg);border-color:var(--pass-line);border-left-color:var(--pass)}\n"
    ".gb-note-warn{color:#5a3900;background:var(--warn-bg);border-color:var(--warn-line);border-left-color:#b07800}\n"
    ".gb-note-fail{color:#6e1410;background:var(--fail-bg);border-color:var(--fail-line);border-left-color:var(--fail)}\n"
    ".gb-footer{margin-top:40px;padding-top:10px;border-top:1px solid var(--rule);color:var(--muted);font-size:12.5px}\n"
    "@media (max-width:900px){.gb-page{margin:0;padding:20px 18px;border-radius:0}"
    ".gb-cols-3,.gb-cols-4,.gb-cols-5,.gb-cols-6{grid-template-columns:repeat(2,minmax(0,1fr))}"
    ".gb-toc>ol{columns:1}}\n"
    "@page{size:A4;margin:14mm 12mm 16mm}\n"
    "@media print{body{background:#fff;font-size:10pt}"
    ".gb-page{max-width:none;margin:0;padding:0;box-shadow:none;border-radius:0}"
    "h1{font-size:20pt}h2{font-size:14pt;margin-top:18pt}h3{font-size:11.5pt}"
    "h2,h3{break-after:avoid}figure,.gb-cell,.gb-note,.gb-toc,.gb-facts,tr{break-inside:avoid}"
    "h2{break-before:auto}a{color:inherit;text-decoration:none}"
    ".gb-table{font-size:9pt}"
    "*{-webkit-print-color-adjust:exact;print-color-adjust:exact}}\n";

static void render_toc(const gb_report *r, gb_buf *b)
{
    gb_buf_append(b, "<nav class=\"gb-toc\" aria-label=\"Contents\"><p class=\"gb-toc-title\">Contents</p>\n<ol>");
    int open_sub = 0, open_item = 0;
    for (size_t i = 0; i < r->ntoc; i++) {
        const toc_entry *e = &r->toc[i];
        if (e->level == 2) {
            if (open_sub) { gb_buf_append(b, "</ol>"); open_sub = 0; }
            if (open_item) gb_buf_append(b, "</li>\n");
            gb_buf_append(b, "<li>");
            open_item = 1;
        } else {
            if (!open_item) { gb_buf_append(b, "<li>"); open_item = 1; }
            if (!open_sub) { gb_buf_append(b, "<ol>"); open_sub = 1; }
            gb_buf_append(b, "<li>");
        }
        gb_buf_printf(b, "<a href=\"#%s\">", e->id);
        gb_buf_append_html(b, e->text);
        gb_buf_append(b, "</a>");
        if (e->level == 3)
            gb_buf_append(b, "</li>");
    }
    if (open_sub) gb_buf_append(b, "</ol>");
    if (open_item) gb_buf_append(b, "</li>");
    gb_buf_append(b, "</ol></nav>\n");
}

int gb_report_render(const gb_report *r, gb_buf *out)
{
    if (check_report(r) != GB_OK)
        return GB_EINVAL;
    if (out == NULL)
        return gb_error_set(GB_EINVAL, "no output buffer");
    if (r->in_table)
        return gb_error_set(GB_EINVAL, "a table is still open (call gb_report_table_end)");
    if (r->in_grid)
        return gb_error_set(GB_EINVAL, "a chart grid is still open (call gb_report_grid_end)");
    if (out->status != GB_OK)
        return out->status;
    size_t mark = out->len;
    gb_buf *b = out;
    gb_buf_append(b, "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
                     "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    if (r->tool != NULL) {
        gb_buf_append(b, "<meta name=\"generator\" content=\"");
        gb_buf_append_html(b, r->tool);
        gb_buf_append(b, "\">\n");
    }
    gb_buf_append(b, "<title>");
    gb_buf_append_html(b, r->title);
    gb_buf_append(b, "</title>\n<style>\n");
    gb_buf_append(b, css);
    gb_buf_append(b, "</style>\n</head>\n<body>\n<div class=\"gb-page\">\n<header class=\"gb-header\">\n<h1>");
    gb_buf_append_html(b, r->title);
    gb_buf_append(b, "</h1>\n");
    if (r->subtitle != NULL) {
        gb_buf_append(b, "<p class=\"gb-subtitle\">");
        gb_buf_append_html(b, r->subtitle);
        gb_buf_append(b, "</p>\n");
    }
    gb_buf_append(b, "</header>\n");
    if (r->ntoc >= 2)
        render_toc(r, b);
    gb_buf_append(b, "<main>\n");
    if (r->body.data != NULL)
        gb_buf_append_n(b, r->body.data, r->body.len);
    if (r->in_facts)
        gb_buf_append(b, "</dl>\n");
    gb_buf_append(b, "</main>\n");
    if (r->tool != NULL || r->date != NULL) {
        gb_buf_append(b, "<footer class=\"gb-footer\">Generated");
        if (r->tool != NULL) {
            gb_buf_append(b, " by ");
            gb_buf_append_html(b, r->tool);
        }
        if (r->date != NULL) {
            gb_buf_append(b, " on ");
            gb_buf_append_html(b, r->date);
        }
        gb_buf_append(b, ". Self-contained page: no scripts, no network resources.</footer>\n");
    }
    gb_buf_append(b, "</div>\n</body>\n</html>\n");
    if (b->status != GB_OK) {
        int rc = b->status;
        b->status = GB_OK;
        b->len = mark;
        if (b->data != NULL)
            b->data[mark] = '\0';
        return rc;
    }
    return GB_OK;
}

int gb_report_write(const gb_report *r, const char *path)
{
    gb_buf b = GB_BUF_INIT;
    int rc = gb_report_render(r, &b);
    if (rc != GB_OK) {
        gb_buf_free(&b);
        return rc;
    }
    gb_atomic_file *f = gb_atomic_open(path);
    if (f == NULL) {
        gb_buf_free(&b);
        return gb_error_code();
    }
    /* a short write sets the stream's error flag: gb_atomic_commit reports GB_EIO and
     * removes the temporary file */
    fwrite(b.data, 1, b.len, gb_atomic_stream(f));
    gb_buf_free(&b);
    return gb_atomic_commit(f);
}

int gbr_report_add_svg(gb_report *r, const char *id, const char *svg, const char *caption)
{
    if (check_report(r) != GB_OK || svg == NULL || id == NULL)
        return gb_error_set(GB_EINVAL, svg == NULL ? "no figure" : "no report or id");
    if (r->in_table || r->in_grid)
        return gb_error_set(GB_EINVAL, "cannot add a figure inside an open table or grid");
    int rc = check_new_id(r, id, "figure");
    if (rc != GB_OK)
        return rc;
    op o = op_begin(r);
    close_facts(r);
    gb_buf_printf(&r->body, "<figure class=\"gb-figure\" id=\"%s\">", id);
    gb_buf_append(&r->body, svg);
    if (caption != NULL && caption[0] != '\0') {
        gb_buf_printf(&r->body, "<figcaption><span class=\"gb-fignum\">Figure %zu.</span> ", r->nfig + 1);
        gb_buf_append_html(&r->body, caption);
        gb_buf_append(&r->body, "</figcaption>");
    }
    gb_buf_append(&r->body, "</figure>\n");
    if ((rc = op_end(r, o, GB_OK)) != GB_OK)
        return rc;
    if ((rc = register_id(r, id)) != GB_OK) {
        op_end(r, o, rc);
        return rc;
    }
    if (caption != NULL && caption[0] != '\0')
        r->nfig++;
    return GB_OK;
}
