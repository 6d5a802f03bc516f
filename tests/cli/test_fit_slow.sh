#!/usr/bin/env bash
# The known answer of docs/fit.md: a campaign whose bench is the model itself with
# both masses +10 %, the worm's y bearing -20 % and beta x 2 (radau5, rtol 1e-10, so
# that the simulations' own error stays far below the parameters' effect) is fitted
# from the shipped start; every parameter must be identifiable and recovered to 1e-3
# relative, inside its bounds. 30 s on two quiet cores (over two minutes on a loaded
# machine): labelled slow.
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/fit_campaign.sh"
export GB_NO_PROGRESS=1
make_fit_campaign c 1e-10 1e-16 radau5 inertia.worm_mass_kg=0.88 inertia.gear_mass_kg=0.99 \
    stiffness.bearing_worm_y_N_per_m=8e7 damping.beta_s=1e-3 || fail "building the campaign"
expect 0 "fit of four parameters" -- "$G" fit c/campaign.ini --free inertia.worm_mass_kg \
    --free inertia.gear_mass_kg --free stiffness.bearing_worm_y_N_per_m --free damping.beta_s \
    --max-iter 40 -o f --json
check "recovered to 1e-3 relative" "
truth = {'inertia.worm_mass_kg': 0.88, 'inertia.gear_mass_kg': 0.99,
         'stiffness.bearing_worm_y_N_per_m': 8e7, 'damping.beta_s': 1e-3}
start = {'inertia.worm_mass_kg': 0.8, 'inertia.gear_mass_kg': 0.9,
         'stiffness.bearing_worm_y_N_per_m': 1e8, 'damping.beta_s': 5e-4}
for k, t in truth.items():
    p = d['parameters'][k]
    assert p['start'] == start[k], (k, p)
    assert abs(p['value'] / t - 1) < 1e-3, (k, p['value'], t)
    assert p['identifiable'] is True, (k, p)
    assert p['lo'] < p['value'] < p['hi']
    assert abs(p['value'] - t) < 2 * p['stderr'], (k, p['value'], t, p['stderr'])
assert d['solver']['converged'] is True
# a bench that is the model: the residuals are the noise, far below the adequacy limit
# (GB_FIT_MAX_REDUCED_CHI2 = 4) above which no parameter would be called identifiable
assert d['objective']['reduced_chi2'] < 4, d['objective']
"
exit $((failures > 0))
