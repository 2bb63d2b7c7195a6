/*
 * The phases of an FMU instance and the sets of them that shell_common.c checks calls
 * against: one list for the ODE models' core (model_core.h) and the discrete blocks'
 * (block_core.h).
 */
#ifndef COSIM_SHELL_PHASES_H
#define COSIM_SHELL_PHASES_H

typedef enum {
    PHASE_INSTANTIATED = 1,
    PHASE_INITIALIZATION = 2,
    PHASE_RUNNING = 4, /* CS: stepping; ME: event or continuous-time mode */
    PHASE_TERMINATED = 8,
    PHASE_ERROR = 16
} Phase;

#define ALL_PHASES (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_RUNNING | \
                    PHASE_TERMINATED | PHASE_ERROR)
#define SETUP_PHASES (PHASE_INSTANTIATED | PHASE_INITIALIZATION)
#define LIVE_PHASES (PHASE_INITIALIZATION | PHASE_RUNNING | PHASE_TERMINATED)

#endif
