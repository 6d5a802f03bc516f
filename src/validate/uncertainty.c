/* The uncertainty of a sampled sweep (docs/uncertainty.md): percentile bands of the
 * Index_TSA of each bearing force, of the TE and of the efficiency over the design's
 * points, and for Saltelli's design the first-order (Saltelli 2010) and total (Jansen
 * 1999) Sobol' indices of each with bootstrap intervals (src/validate/sample.c). Computed
 * on a whole result: after the merge of the shards. */
#include "gearbench/insights.h"

#include "gearbench/error.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *const QUANTITY[GB_SWEEP_QUANTITIES] = {
    "index_tsa.bearing_worm_x", "index_tsa.bearing_worm_y", "index_tsa.bearing_worm_z",
    "index_tsa.bearing_gear_x", "index_tsa.bearing_gear_y", "index_tsa.bearing_gear_z",
    "index_tsa.te", "efficiency"};

const char *gb_sweep_quantity_name(size_t q)
{
    return q < GB_SWEEP_QUANTITIES ? QUANTITY[q] : NULL;
}

const char *gb_sweep_quantity_unit(size_t q)
{
    return q < 6 ? "N" : q == 6 ? "m" : q == 7 ? "" : NULL;
}

double gb_sweep_quantity_value(const gb_contributions *c, size_t q)
{
    if (c == NULL || q >= GB_SWEEP_QUANTITIES)
        return NAN;
    if (q < 6)
        return c->bearing_index[q / 3][q % 3];
    return q == 6 ? c->te_index : c->efficiency;
}

int gb_sweep_uncertainty_compute(const gb_sweep_result *r, gb_sweep_uncertainty *out)
{
    if (r == NULL || out == NULL)
        return gb_error_set(GB_EINVAL, "uncertainty: NULL argument");
    const gb_sweep *g = gb_sweep_result_grid(r);
    gb_sweep_design design = gb_sweep_design_kind(g);
    if (design == GB_SWEEP_GRID)
        return gb_error_set(GB_EINVAL, "uncertainty: a grid sweep (--vary) has no distributions");
    size_t rows = gb_sweep_point_count(g), shard, shards;
    gb_sweep_result_shard(r, &shard, &shards);
    if (shards != 1 || gb_sweep_result_count(r) != rows)
        return gb_error_set(GB_EINVAL, "uncertainty: the result holds %zu of the design's %zu "
                            "points (shard %zu/%zu): merge the shards first",
                            gb_sweep_result_count(r), rows, shard, shards);
    memset(out, 0, sizeof *out);
    out->design = design;
    out->n_factors = gb_sweep_factor_count(g);
    out->points = rows;
    out->sobol = design == GB_SWEEP_SALTELLI;
    double *y = malloc(rows * sizeof *y);
    if (y == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t i = 0; i < rows; i++)
        out->failed += gb_sweep_result_point(r, i)->status != GB_OK;
    size_t n = gb_sweep_samples(g), d = out->n_factors;
    /* the bands: every LHS point, or Saltelli's A and B rows (2n independent draws of
     * the inputs; the AB_i rows repeat them column by column) */
    size_t band_rows = design == GB_SWEEP_LHS ? rows : 2 * n;
    int rc = GB_OK;
    for (size_t q = 0; q < GB_SWEEP_QUANTITIES && rc == GB_OK; q++) {
        gb_sweep_uq_quantity *u = &out->q[q];
        for (size_t i = 0; i < rows; i++) {
            const gb_sweep_point *pt = gb_sweep_result_point(r, i);
            y[i] = pt->status == GB_OK ? gb_sweep_quantity_value(&pt->result, q) : NAN;
        }
        rc = gb_sample_band_compute(y, band_rows, &u->band);
        for (size_t j = 0; j < GB_SWEEP_MAX_FACTORS; j++)
            u->S[j] = u->ST[j] = u->S_lo[j] = u->S_hi[j] = u->ST_lo[j] = u->ST_hi[j] = NAN;
        u->sobol.mean = u->sobol.var = NAN;
        if (rc == GB_OK && out->sobol)
            rc = gb_sobol_indices(y, n, d, u->S, u->ST, GB_SWEEP_BOOTSTRAP, gb_sweep_seed(g),
                                  u->S_lo, u->S_hi, u->ST_lo, u->ST_hi, &u->sobol);
    }
    free(y);
    return rc;
}
