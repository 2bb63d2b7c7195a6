/* The FMI calls of the compiled step loop (loop.c) for FMU instances (units).
 *
 * cf_get:  for a unit, every output run: GetReal / GetFloat64 into the master's buffer
 *          (a unit with direct feedthrough first sets its inputs, as the block does).
 * cf_step: for a unit, every input run:  SetReal / SetFloat64 from the buffer, then
 *          DoStep(t, h).
 * cf_post: for a unit whose FMU runs in a host process (its proxy offers `post`): its
 *          inputs, then the doStep posted without waiting (cosim_proxy_step_post); the
 *          loop posts every such unit of a step first, so that the hosts step at the same
 *          time, and cf_step then takes the posted step's reply through DoStep itself.
 * A run is (value references, their count, address of adjacent doubles, value count). On the first
 * status worse than warning (or an FMI 3.0 terminateSimulation) the call stops and
 * reports which function failed; the caller raises the error.
 */
#include <stdbool.h>
#include <stddef.h>

typedef int (*get2_t)(void *, const unsigned *, size_t, double *);
typedef int (*set2_t)(void *, const unsigned *, size_t, const double *);
typedef int (*get3_t)(void *, const unsigned *, size_t, double *, size_t);
typedef int (*set3_t)(void *, const unsigned *, size_t, const double *, size_t);
typedef int (*step2_t)(void *, double, double, int);
typedef int (*step3_t)(void *, double, double, bool, bool *, bool *, bool *, double *);
typedef int (*post_t)(void *, double, double);

typedef struct {
    const unsigned *vr;
    size_t n;         /* value references */
    double *values;
    size_t count;     /* values (FMI 3.0 arrays: more than references) */
} cf_run;

typedef struct {
    int version;            /* 2 or 3 */
    void *instance;
    void *set, *get, *step; /* the FMU's functions */
    const cf_run *inputs;
    size_t n_inputs;
    const cf_run *outputs;
    size_t n_outputs;
    double last_successful; /* FMI 3.0 doStep's lastSuccessfulTime */
    int early_return;       /* and its earlyReturn */
    int feedthrough;        /* set the inputs before getting the outputs */
    void *post;             /* an isolated FMU's cosim_proxy_step_post, or NULL */
    int posted;             /* its step of this phase is posted: cf_step takes the reply */
} cf_unit;

enum { CF_SET = 1, CF_GET = 2, CF_STEP = 3, CF_TERMINATE = 4 };

static int cf_set(cf_unit *u) {
    for (size_t r = 0; r < u->n_inputs; r++) {
        const cf_run *run = &u->inputs[r];
        int s = u->version == 3
            ? ((set3_t)u->set)(u->instance, run->vr, run->n, run->values, run->count)
            : ((set2_t)u->set)(u->instance, run->vr, run->n, run->values);
        if (s > 1) return s;
    }
    return 0;
}

int cf_get(cf_unit *u, int *function) {
    int s;
    if (u->feedthrough && (s = cf_set(u)) != 0) { *function = CF_SET; return s; }
    for (size_t r = 0; r < u->n_outputs; r++) {
        const cf_run *run = &u->outputs[r];
        s = u->version == 3
            ? ((get3_t)u->get)(u->instance, run->vr, run->n, run->values, run->count)
            : ((get2_t)u->get)(u->instance, run->vr, run->n, run->values);
        if (s > 1) { *function = CF_GET; return s; }
    }
    return 0;
}

/* set the inputs and post the step of an isolated unit (nothing for another, or on a
 * failure: cf_step then does it all and reports it) */
static void cf_post(cf_unit *u, double t, double h) {
    u->posted = 0;
    if (!u->post || cf_set(u)) return;
    u->posted = ((post_t)u->post)(u->instance, t, h) == 0;
}

int cf_step(cf_unit *u, double t, double h, int *function) {
    int s = 0;
    if (u->posted) u->posted = 0;  /* the inputs went with the posted step */
    else s = cf_set(u);
    if (s) { *function = CF_SET; return s; }
    if (u->version == 3) {
        bool event = false, terminate = false, early = false;
        s = ((step3_t)u->step)(u->instance, t, h, true, &event, &terminate, &early,
                               &u->last_successful);
        u->early_return = early;
        if (s <= 1 && terminate) { *function = CF_TERMINATE; return s; }
    } else {
        s = ((step2_t)u->step)(u->instance, t, h, 1);
    }
    if (s > 1) { *function = CF_STEP; return s; }
    return 0;
}
