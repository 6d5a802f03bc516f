/* The colour scale of the map images (src/report/ordermap_write.c, campbell_bench.c):
 * viridis, perceptually uniform and readable in grey, at nine points linearly between. */
#ifndef GB_REPORT_VIRIDIS_H
#define GB_REPORT_VIRIDIS_H

/* t in [0, 1] (clamped) -> rgb[3] */
void gbr_viridis(double t, unsigned char *rgb);

#endif
