/* GB_API marks the functions of the public interface: the shared library is built with
 * -fvisibility=hidden, so only what is declared with GB_API in include/gearbench/ is
 * exported (docs/library.md). Include-only; every public header includes it. */
#ifndef GEARBENCH_API_H
#define GEARBENCH_API_H

#if defined(__GNUC__) || defined(__clang__)
#define GB_API __attribute__((visibility("default")))
#else
#define GB_API
#endif

#endif
