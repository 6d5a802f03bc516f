/* The Campbell diagram's pieces (src/report/campbell_bench.c, not installed), shared by
 * the `campbell --recording` page and the check-3 section of a validation's report
 * (src/report/runup_report.c), so that both draw and tabulate the diagram alike
 * (docs/campbell.md "The bench map underneath", docs/validate.md "Check 3"). */
#ifndef GB_CAMPBELL_FIGURE_H
#define GB_CAMPBELL_FIGURE_H

#include <jansson.h>

#include "gearbench/campbell_bench.h"
#include "gearbench/report.h"

/* A bench over a map computed elsewhere (a frequency map, n_rpm >= 1, n_axis >= 2),
 * borrowed: it must outlive the result, whose destroy does not free it. source and tach
 * are copied (they name the map on the page); peak_window in (0, 1). NULL with
 * GB_EINVAL / GB_ENOMEM. */
gb_campbell_bench *gbr_campbell_bench_borrow(const gb_ordermap_result *map, const char *source,
                                             const char *tach, double peak_window);

/* The diagram of channel ch over its map, one <svg> appended to b (viewBox 960 x 500);
 * id (1..48 characters of [A-Za-z0-9_-]) makes its clip path unique on the page. The
 * peaks must be those of c (gb_campbell_bench_peaks). */
int gbr_campbell_figure(const gb_campbell *c, const gb_campbell_bench *bench, size_t ch, const char *id,
                        gb_buf *b);

/* The crossings' table (one row per crossing and channel: the line, the mode, the
 * model's crossing speed, the bench's resonance speed near it, their difference, the
 * frequency, the bench amplitude, the damping ratio) with id and caption; no rows when
 * there is no crossing (the caller says so). */
int gbr_campbell_table(gb_report *rep, const gb_campbell *c, const gb_campbell_bench *bench, const char *id,
                       const char *caption);

/* The crossings of gb_campbell_bench_json (each with its "bench" list): a new array
 * reference; NULL on GB_ENOMEM / GB_EINVAL. */
json_t *gbr_campbell_crossings_json(const gb_campbell *c, const gb_campbell_bench *bench);

#endif
