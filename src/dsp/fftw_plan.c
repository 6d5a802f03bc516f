/* FFTW plans made and destroyed under one lock (see fftw_plan.h). */
#include "fftw_plan.h"

#include <pthread.h>

static pthread_mutex_t planner = PTHREAD_MUTEX_INITIALIZER;

fftw_plan gb_fftw_plan_r2c(int n, double *in, fftw_complex *out)
{
    pthread_mutex_lock(&planner);
    fftw_plan p = fftw_plan_dft_r2c_1d(n, in, out, FFTW_ESTIMATE);
    pthread_mutex_unlock(&planner);
    return p;
}

fftw_plan gb_fftw_plan_c2r(int n, fftw_complex *in, double *out)
{
    pthread_mutex_lock(&planner);
    fftw_plan p = fftw_plan_dft_c2r_1d(n, in, out, FFTW_ESTIMATE);
    pthread_mutex_unlock(&planner);
    return p;
}

fftwf_plan gb_fftwf_plan_r2c(int n, float *in, fftwf_complex *out)
{
    pthread_mutex_lock(&planner);
    fftwf_plan p = fftwf_plan_dft_r2c_1d(n, in, out, FFTW_ESTIMATE);
    pthread_mutex_unlock(&planner);
    return p;
}

fftwf_plan gb_fftwf_plan_c2c_backward(int n, fftwf_complex *in, fftwf_complex *out)
{
    pthread_mutex_lock(&planner);
    fftwf_plan p = fftwf_plan_dft_1d(n, in, out, FFTW_BACKWARD, FFTW_ESTIMATE);
    pthread_mutex_unlock(&planner);
    return p;
}

fftwf_plan gb_fftwf_plan_c2c_forward(int n, fftwf_complex *in, fftwf_complex *out)
{
    pthread_mutex_lock(&planner);
    fftwf_plan p = fftwf_plan_dft_1d(n, in, out, FFTW_FORWARD, FFTW_ESTIMATE);
    pthread_mutex_unlock(&planner);
    return p;
}

void gb_fftwf_destroy(fftwf_plan p)
{
    if (p == NULL)
        return;
    pthread_mutex_lock(&planner);
    fftwf_destroy_plan(p);
    pthread_mutex_unlock(&planner);
}

void gb_fftw_destroy(fftw_plan p)
{
    if (p == NULL)
        return;
    pthread_mutex_lock(&planner);
    fftw_destroy_plan(p);
    pthread_mutex_unlock(&planner);
}
