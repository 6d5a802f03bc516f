/* gearbench/ordermap_report.h — order maps as files (docs/orders.md "Outputs"): the JSON
 * document, a CSV table, an HDF5 recording and a self-contained HTML page whose maps
 * are colour images (PNG, embedded as data URIs) with axes, a colour bar and order
 * lines. The results come from gb_ordermap_run (gearbench/ordermap_run.h). */
#ifndef GEARBENCH_ORDERMAP_REPORT_H
#define GEARBENCH_ORDERMAP_REPORT_H

#include "gearbench/api.h"

#include <jansson.h>

#include "gearbench/ordermap_run.h"

#ifdef __cplusplus
extern "C" {
#endif

/* {"rpm": [bin centres], "orders": [order axis] (a frequency map: "frequency_hz"
 * instead), "channels": {NAME: {"unit", "amplitude": [[one row per rpm bin, one value
 * per line]]}}, "kind": "order"|"frequency", "amplitude": "peak", "averaging": "power",
 * "window": "hann", "frames_per_bin", "rpm_step", "overlap", "frame_samples",
 * "hop_samples", "frames", "tach", "first_edge_s", "last_edge_s", "min_rpm", "max_rpm";
 * an order map adds "samples_per_rev", "window_revolutions", "resolution_orders",
 * "revolutions"; a frequency map "sample_rate_hz", "resolution_hz"}. tach may be NULL.
 * New reference (json_decref), NULL on GB_ENOMEM. */
GB_API json_t *gb_ordermap_json(const gb_ordermap_result *r, const char *tach);

/* Write by the file name's extension (case-insensitive): .json (the document above),
 * .csv (one row per speed bin and line: rpm, order or frequency_hz, frames, then one
 * column per channel), .html/.htm (the page), anything else HDF5 (a gearbench
 * recording: each channel's map row-major as one channel of n_rpm n_axis samples, the
 * channels "rpm", "orders" or "frequency_hz" and "frames_per_bin", meta domain =
 * "ordermap" or "frequencymap", n_rpm, n_axis, amplitude = "peak", and the JSON's
 * numbers). Files are written atomically (nothing is left on failure): GB_ECANTCREAT,
 * GB_EIO, GB_ENOMEM. `title` (may be NULL) heads the page; tool_version and date
 * (may be NULL) its footer. */
GB_API int gb_ordermap_write(const gb_ordermap_result *r, const char *path, const char *tach,
                             const char *title, const char *tool_version, const char *date);

/* The page alone (what .html writes). */
GB_API int gb_ordermap_write_html(const gb_ordermap_result *r, const char *path, const char *tach,
                                  const char *title, const char *tool_version, const char *date);

#ifdef __cplusplus
}
#endif
#endif
