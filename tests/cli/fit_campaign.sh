# Shared by test_fit.sh and test_fit_slow.sh (sourced after lib.sh): a campaign whose
# "bench" is the model itself with known parameters. make_fit_campaign DIR RTOL ATOL
# INTEGRATOR TRUE_SETS... writes DIR/model.ini (the shipped parameters with that
# integrator and those tolerances, the mesh surface by its absolute path), the bench
# recordings DIR/bench/*.h5 (gearbench simulate with the true values) and
# DIR/campaign.ini: 6000 and 7200 rpm at 4 N m and 6000 rpm at 8 N m (one speed and one
# torque series for check 2), 0.45 s each (the gear tach's one revolution at 6000 rpm).
make_fit_campaign() {
    local dir=$1 rtol=$2 atol=$3 integ=$4
    shift 4
    local src="${GB_SOURCE_DIR:-$HERE/../..}/datasets"
    mkdir -p "$dir/bench"
    sed -e "s|^mesh_surface = .*|mesh_surface = $(readlink -f "$src/mesh-stiffness.csv")|" \
        -e "s|^integrator = .*|integrator = $integ|" -e "s|^rtol = .*|rtol = $rtol|" \
        -e "s|^atol = .*|atol = $atol|" "$src/worm-gear.ini" > "$dir/model.ini"
    local sets=()
    for s in "$@"; do sets+=(--set "$s"); done
    for t in 6000:4 7200:4 6000:8; do
        local r=${t%%:*} q=${t#*:}
        "$G" simulate --params "$dir/model.ini" "${sets[@]}" --set operation.worm_speed_rpm=$r \
            --set operation.gear_torque_Nm=$q --set simulation.duration_s=0.45 \
            -o "$dir/bench/${r}rpm_${q}Nm.h5" > /dev/null || return 1
    done
    cat > "$dir/campaign.ini" <<EOC
[campaign]
name = model as bench
params = model.ini
sim_duration_s = 0.45
[pairs]
bearing_worm_x = bearing_worm_x
bearing_worm_y = bearing_worm_y
bearing_worm_z = bearing_worm_z
bearing_gear_x = bearing_gear_x
bearing_gear_y = bearing_gear_y
bearing_gear_z = bearing_gear_z
[test 6000rpm_4Nm]
recording = bench/6000rpm_4Nm.h5
worm_speed_rpm = 6000
gear_torque_Nm = 4
[test 7200rpm_4Nm]
recording = bench/7200rpm_4Nm.h5
worm_speed_rpm = 7200
gear_torque_Nm = 4
[test 6000rpm_8Nm]
recording = bench/6000rpm_8Nm.h5
worm_speed_rpm = 6000
gear_torque_Nm = 8
EOC
}
