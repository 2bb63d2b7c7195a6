/*
 * What the generated code of one model provides to the generic FMI shell.
 *
 * The generated header model_defs.h defines the sizes and the value-reference layout:
 *   NX states, NU inputs, NP model parameters, NYA outputs that are not states;
 *   value references: states [VR_X, VR_X+NX), their derivatives [VR_DX, VR_DX+NX),
 *   inputs [VR_U, VR_U+NU), parameters [VR_P, VR_P+NP), the integrator tolerance VR_TOL,
 *   algebraic outputs [VR_YA, VR_YA+NYA); NV value references in all;
 * and the tables MODEL_VARIABLE_NAMES[NV], MODEL_START_VALUES[NV],
 * MODEL_STATE_START_CALCULATED[NX] (1 where a state's start depends on parameters) and
 * MODEL_STATE_NOMINALS[NX].
 *
 * The generated model code defines the functions below; each returns 0 on success.
 * Arrays: x (NX), u (NU), p (NP), dx (NX), ya (NYA), x_start (NX),
 * jac ((NX + NYA) x (NX + NU), column-major: d[dx; ya] / d[x; u]).
 */
#ifndef COSIM_MODEL_INTERFACE_H
#define COSIM_MODEL_INTERFACE_H

int model_derivatives(const double *x, const double *u, const double *p, double *dx);
int model_outputs(const double *x, const double *u, const double *p, double *ya);
int model_start(const double *p, double *x_start);
int model_jacobian(const double *x, const double *u, const double *p, double *jac);

#endif
