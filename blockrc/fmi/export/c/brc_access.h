/* brc_access.h -- FMI variables by value reference, for FMI 2 and FMI 3 alike.
 *
 * A value reference names a scalar (FMI 2) or an array (FMI 3, elements
 * row-major); `values` holds all their elements in the order of `vr`. On failure
 * the functions return -1 with e->message saying which variable and why; the FMI
 * functions log it with their own name.
 */
#ifndef BRC_ACCESS_H
#define BRC_ACCESS_H

#include <stddef.h>
#include "brc_engine.h"

/* Number of scalar values behind vr[0..nvr), or -1 (message set) for an unknown reference. */
static long brc_value_count(BrcEngine *e, const unsigned int *vr, size_t nvr);

static int brc_get_real(BrcEngine *e, const unsigned int *vr, size_t nvr, double *values, size_t n_values);

/* Inputs, parameters and (before initialisation) states; a value outside the
   variable's [min, max] is refused and nothing of that variable is applied. */
static int brc_set_real(BrcEngine *e, const unsigned int *vr, size_t nvr, const double *values, size_t n_values);

/* d unknowns = J d knowns (directional) or d knowns = J^T d unknowns (adjoint), J the
   Jacobian of (outputs, derivatives) with respect to (inputs, continuous states). */
static int brc_directional_derivative(BrcEngine *e, const unsigned int *unknowns, size_t n_unknowns,
                                      const unsigned int *knowns, size_t n_knowns, const double *seed,
                                      size_t n_seed, double *sensitivity, size_t n_sensitivity);
static int brc_adjoint_derivative(BrcEngine *e, const unsigned int *unknowns, size_t n_unknowns,
                                  const unsigned int *knowns, size_t n_knowns, const double *seed, size_t n_seed,
                                  double *sensitivity, size_t n_sensitivity);

#endif
