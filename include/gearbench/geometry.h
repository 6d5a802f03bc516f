/* gearbench/geometry.h — the worm gear's kinematic formulas that more than one layer needs
 * (the model, the transmission error, the CLI's and the results' reports): one function
 * per formula, in src/common (docs/design.md). */
#ifndef GEARBENCH_GEOMETRY_H
#define GEARBENCH_GEOMETRY_H

#include "gearbench/api.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The worm's lead angle lambda (rad) from the teeth and the pitch radii:
 * tan(lambda) = Z_w R_g / (Z_g R_w) (docs/model.md: a lead angle that disagreed with the
 * radii would make the rigid motion compress the mesh). worm_starts Z_w >= 1, gear_teeth
 * Z_g >= 1, radii in m > 0; NAN otherwise. */
GB_API double gb_worm_lead_angle(int worm_starts, int gear_teeth, double worm_radius_m,
                                 double gear_radius_m);

#ifdef __cplusplus
}
#endif
#endif
