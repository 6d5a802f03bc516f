/* tests/support/recording_fixtures.c — see recording_fixtures.h */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "recording_fixtures.h"
#include "gearbench/error.h"
#include "gearbench/tach.h"

#include <stdlib.h>

void gb_test_add_tachs(gb_recording *rec, double (*theta)(double), size_t n, double fs,
                       int set_worm_ppr)
{
    const double theta_rate = 5000.0;
    const size_t nth = (size_t)((double)n / fs * theta_rate) + 10;
    double *th = malloc(nth * sizeof *th), *x = malloc(n * sizeof *x);
    assert_non_null(th);
    assert_non_null(x);
    for (size_t k = 0; k < nth; k++)
        th[k] = theta((double)k / theta_rate);
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    assert_int_equal(gb_pulse_synthesize(th, nth, theta_rate, x, n, fs, &so, NULL, NULL), GB_OK);
    assert_int_equal(gb_recording_add(rec, "tach_worm", "V", fs, x, n), GB_OK);
    if (set_worm_ppr)
        assert_int_equal(gb_recording_set_ppr(rec, gb_recording_count(rec) - 1, 25), GB_OK);
    for (size_t k = 0; k < nth; k++)
        th[k] /= 30.0;
    gb_pulse_synth_options_init(&so, 215);
    assert_int_equal(gb_pulse_synthesize(th, nth, theta_rate, x, n, fs, &so, NULL, NULL), GB_OK);
    assert_int_equal(gb_recording_add(rec, "tach_gear", "V", fs, x, n), GB_OK);
    assert_int_equal(gb_recording_set_ppr(rec, gb_recording_count(rec) - 1, 215), GB_OK);
    free(th);
    free(x);
}

void gb_test_h5_string_attr(hid_t obj, const char *name, const char *value)
{
    hid_t type = H5Tcopy(H5T_C_S1), space = H5Screate(H5S_SCALAR);
    H5Tset_size(type, H5T_VARIABLE);
    hid_t attr = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    assert_true(attr >= 0);
    assert_true(H5Awrite(attr, type, &value) >= 0);
    H5Aclose(attr);
    H5Sclose(space);
    H5Tclose(type);
}

void gb_test_h5_number_attr(hid_t obj, const char *name, hid_t ftype, hid_t mtype, const void *v)
{
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t attr = H5Acreate2(obj, name, ftype, space, H5P_DEFAULT, H5P_DEFAULT);
    assert_true(attr >= 0);
    assert_true(H5Awrite(attr, mtype, v) >= 0);
    H5Aclose(attr);
    H5Sclose(space);
}
