/* Thread-safe FFTW planning. Only fftw_execute is thread-safe in FFTW; making and
 * destroying plans touch the planner's global state. Every plan the library makes goes
 * through these, under one mutex, so callers may create processors (gb_orders,
 * gb_resampler, gb_chain_run, gb_shape_compare) from several threads at once. */
#ifndef GB_DSP_FFTW_PLAN_H
#define GB_DSP_FFTW_PLAN_H

#include <fftw3.h>

/* FFTW_ESTIMATE plans (reproducible bit for bit); NULL when FFTW cannot plan. */
fftw_plan gb_fftw_plan_r2c(int n, double *in, fftw_complex *out);
fftw_plan gb_fftw_plan_c2r(int n, fftw_complex *in, double *out);
/* NULL is a no-op. */
void gb_fftw_destroy(fftw_plan p);
/* Single precision, for the resampler's blocks: r2c, the c2c backward transform that
 * takes both of its branches at once, and the half-size c2c forward (with the backward)
 * of a real block without anti-aliasing. */
fftwf_plan gb_fftwf_plan_r2c(int n, float *in, fftwf_complex *out);
fftwf_plan gb_fftwf_plan_c2c_backward(int n, fftwf_complex *in, fftwf_complex *out);
fftwf_plan gb_fftwf_plan_c2c_forward(int n, fftwf_complex *in, fftwf_complex *out);
void gb_fftwf_destroy(fftwf_plan p);

#endif
