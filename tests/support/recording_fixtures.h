/* tests/support/recording_fixtures — pieces of test recordings shared by the chain and
 * reader tests: the two tachs of a worm gear pair synthesised from a known worm angle,
 * and the attribute writers for gearbench-recording files made by hand with the HDF5
 * API (as another program would write them). Include after cmocka.h: failures assert. */
#ifndef GB_RECORDING_FIXTURES_H
#define GB_RECORDING_FIXTURES_H

#include <stddef.h>

#include "gearbench/recording.h"

#include <hdf5.h>

/* Adds tach_worm (25 ppr) and tach_gear (215 ppr, the gear of 30 teeth and a 1-start
 * worm: theta / 30), n samples at fs, band-limited pulses through gb_pulse_synthesize
 * from theta(t) (rad) sampled at 5 kHz. The ppr attribute of tach_gear is always set,
 * that of tach_worm when set_worm_ppr. */
void gb_test_add_tachs(gb_recording *rec, double (*theta)(double), size_t n, double fs,
                       int set_worm_ppr);

/* A scalar attribute: a variable-length string, or a number of file type ftype from
 * memory type mtype. */
void gb_test_h5_string_attr(hid_t obj, const char *name, const char *value);
void gb_test_h5_number_attr(hid_t obj, const char *name, hid_t ftype, hid_t mtype, const void *v);

#endif
