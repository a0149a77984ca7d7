/*
 * erodem.h -- the C ABI between OpenFOAM (coupling-lib, demPimpleFoam) and the erodem particle
 * engine (Rust, liberodem.so). This header is the contract: the Rust side generates its types
 * from it with bindgen (build.rs), so both sides compile against one definition.
 *
 * Conventions
 * - Every function returns an erodem_result (or a plain value where it cannot fail); on any
 *   result other than ERODEM_OK, erodem_last_error() gives a message naming what is wrong.
 * - Outputs are written only on success: on an error, the caller's arrays are left untouched.
 * - Arrays travel as (pointer, length); every length is checked. Vector fields are cell-major,
 *   interleaved x,y,z: 3*n_cells doubles, exactly OpenFOAM's volVectorField::primitiveField().
 * - No Rust panic crosses this boundary: it comes back as ERODEM_ERR_PANIC with its message.
 * - A handle is used by one thread at a time. SI units throughout; "kinematic" means divided by
 *   the fluid density rho, as in OpenFOAM's incompressible solvers.
 * Full reference: docs/coupling.md.
 */
#ifndef ERODEM_H
#define ERODEM_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Raised on every incompatible change of this header; the C++ side checks it at start-up. */
#define ERODEM_ABI_VERSION 4

/* Result of every fallible call. The numbers are part of the ABI: never renumber. */
typedef enum erodem_result {
    ERODEM_OK = 0,
    ERODEM_ERR_NULL_ARGUMENT = 1,    /* a required pointer was NULL */
    ERODEM_ERR_LENGTH = 2,           /* an array length differs from 3*n_cells or n_cells */
    ERODEM_ERR_CASE = 3,             /* the case (polyMesh, demProperties) is missing or invalid */
    ERODEM_ERR_NON_FINITE = 4,       /* NaN or infinity in an input or output field */
    ERODEM_ERR_PARTICLE = 5,         /* the particle engine failed (state, contact, injection) */
    ERODEM_ERR_IO = 6,               /* reading or writing a file failed */
    ERODEM_ERR_PANIC = 7,            /* a bug: the engine panicked; the message says where */
    ERODEM_ERR_INVALID_ARGUMENT = 8  /* a value out of range (dt <= 0, rho <= 0, non-UTF-8 path) */
} erodem_result;

/* Opaque engine handle: created by erodem_engine_new, released by erodem_engine_free. */
typedef struct erodem_engine erodem_engine;

/* Fluid state handed to the engine at each fluid time step (all arrays per cell, length checked). */
typedef struct erodem_fluid_in {
    size_t n_cells;         /* cells of this mesh (of this processor in a parallel run) */
    const double *U;        /* fluid velocity [m/s], 3*n_cells */
    size_t U_len;
    const double *p;        /* kinematic pressure p/rho [m^2/s^2], n_cells */
    size_t p_len;
    const double *gradP;    /* kinematic pressure gradient grad(p)/rho [m/s^2], 3*n_cells */
    size_t gradP_len;
    const double *curlU;    /* vorticity curl(U) [1/s], 3*n_cells */
    size_t curlU_len;
    const double *DUDt;     /* material derivative dU/dt + (U.grad)U [m/s^2], 3*n_cells */
    size_t DUDt_len;
    const double *alpha;    /* void fraction the fluid step used [-], n_cells */
    size_t alpha_len;
    double rho;             /* fluid density [kg/m^3] */
    double nu;              /* fluid kinematic viscosity [m^2/s] */
} erodem_fluid_in;

/* Coupling fields the engine returns (caller-owned arrays, written only on success). */
typedef struct erodem_coupling_out {
    double *alpha;          /* new void fraction alpha_f [-], n_cells */
    size_t alpha_len;
    double *Ksl;            /* drag coefficient K_sl [kg m^-3 s^-1], n_cells: the solver adds
                               -fvm::Sp(Ksl/rho, U) */
    size_t Ksl_len;
    double *Sexp;           /* explicit momentum source [N/m^3], 3*n_cells: K_sl <v_p> plus the
                               reactions of lift and virtual mass; the solver adds Sexp/rho */
    size_t Sexp_len;
} erodem_coupling_out;

/* Figures for the log. */
typedef struct erodem_info {
    size_t n_cells;                 /* cells the engine was built for */
    size_t n_particles;             /* particles (clumps) currently in the domain */
    uint64_t n_steps;               /* coupled steps taken since erodem_engine_new */
    double time;                    /* simulated time of the particles [s] */
    double dem_seconds;             /* wall time of the particle step in the last call [s] */
    double exchange_seconds;        /* wall time of checking and copying fields in the last call [s] */
    uint32_t alpha_pressure;        /* 1: the particles feel -V_p grad p and the fluid's pressure
                                       term is -alpha grad p (docs/coupling.md "Pressure"), not
                                       fed back in Sexp; 0: the fluid's term is -grad p */
    double comm_seconds;            /* wall time inside the exchange callback (waiting on the
                                       other ranks included) in the last call [s]; 0 serial */
    uint32_t rank;                  /* this process's rank (0 serial) */
    uint32_t n_ranks;               /* ranks of the run (1 serial) */
} erodem_info;

/* One collective all-to-all exchange of byte buffers among the ranks of a parallel run,
   implemented by the caller (demPimpleFoam: OpenFOAM's PstreamBuffers), so that the Rust
   library needs no MPI of its own. Every rank calls it at the same point. send[k] (send_len[k]
   bytes; send[k] may be NULL when send_len[k] is 0) goes to rank k, for k < n_ranks, the rank
   itself included; on return recv[r] (recv_len[r] bytes) holds what rank r sent to this rank.
   The recv pointers stay valid until the next call with the same ctx. Returns 0 on success;
   anything else fails the engine call with ERODEM_ERR_PARTICLE. It must not throw. */
typedef int32_t (*erodem_exchange_fn)(void *ctx, const uint8_t *const *send, const size_t *send_len,
                                      const uint8_t **recv, size_t *recv_len);

/* How this process takes part in a parallel run (docs/parallel.md). */
typedef struct erodem_parallel {
    uint32_t rank;                  /* this process's rank, < n_ranks */
    uint32_t n_ranks;               /* ranks of the run (decomposePar's numberOfSubdomains) */
    erodem_exchange_fn exchange;    /* the collective exchange; must not be NULL */
    void *ctx;                      /* passed to exchange unchanged */
} erodem_parallel;

/* ERODEM_ABI_VERSION of the library actually loaded. */
uint32_t erodem_abi_version(void);

/* Name of a result code, e.g. "ERODEM_ERR_LENGTH"; "ERODEM_UNKNOWN_RESULT" for other numbers.
   The string is static. */
const char *erodem_result_name(erodem_result result);

/* Copies the message of the last failed call on `engine` into buf (NUL-terminated, truncated to
   len - 1 bytes; buf may be NULL when len is 0) and returns the full message length in bytes
   (without the NUL), 0 when there was no error. With engine == NULL: the last error of any call
   on this thread (the only place where errors of erodem_engine_new are kept). */
size_t erodem_last_error(const erodem_engine *engine, char *buf, size_t len);

/* Creates an engine for the OpenFOAM case at case_dir (for a decomposed run: the processor
   directory). Reads constant/polyMesh and constant/demProperties. *out is set only on success. */
erodem_result erodem_engine_new(const char *case_dir, erodem_engine **out);

/* The engine of one rank of a parallel run (demPimpleFoam -parallel): processor_dir is this
   rank's processor directory (<case>/processor<rank>); the engine reads the undecomposed case
   one folder up (<case>/constant/polyMesh, constant/demProperties) and every rank's
   constant/polyMesh/cellProcAddressing, and takes the fluid fields in this rank's cell
   numbering. Steps, writes and restarts are collective: every rank makes the same calls in the
   same order (n_ranks == 1, one processor directory, is allowed). *out is set only on success. */
erodem_result erodem_engine_new_parallel(const char *processor_dir, const erodem_parallel *parallel,
                                         erodem_engine **out);

/* Releases an engine; NULL is allowed and does nothing. */
void erodem_engine_free(erodem_engine *engine);

/* Advances the particles from `time` to `time + dt` [s] in the fluid state `in` (the fluid at
   `time`), and returns the void fraction and momentum sources for the next fluid step. */
erodem_result erodem_engine_step(erodem_engine *engine, double time, double dt,
                                 const erodem_fluid_in *in, erodem_coupling_out *out);

/* Writes particle state, erosion fields and restart data into the case's time directory
   `time_name` (as OpenFOAM names it, e.g. "0.01"), at OpenFOAM's write times. */
erodem_result erodem_engine_write(erodem_engine *engine, const char *time_name);

/* Before the first step: restores the particle state (particles, contact history, erosion
   sums, statistics, injector) written by erodem_engine_write into the time directory
   `time_name` (its uniform/erodem/), when there is one; otherwise the engine starts fresh and
   says so on stderr. demPimpleFoam calls it once at start-up with the start time's name. */
erodem_result erodem_engine_restart(erodem_engine *engine, const char *time_name);

/* Fills *info (written only on success). */
erodem_result erodem_engine_info(const erodem_engine *engine, erodem_info *info);

#ifdef __cplusplus
}
#endif

#endif /* ERODEM_H */
