/* The worm gear's shared kinematic formulas (gearbench/geometry.h, docs/design.md "one
 * function per formula"). */
#include "gearbench/geometry.h"

#include <math.h>

double gb_worm_lead_angle(int worm_starts, int gear_teeth, double worm_radius_m, double gear_radius_m)
{
    if (worm_starts < 1 || gear_teeth < 1 || !(worm_radius_m > 0.0) || !(gear_radius_m > 0.0))
        return NAN;
    /* this order of operations is the model's since its first version: its bits reach
     * every simulated recording */
    return atan((double)worm_starts * gear_radius_m / ((double)gear_teeth * worm_radius_m));
}
