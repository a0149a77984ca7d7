/*---------------------------------------------------------------------------*\
    erodem coupling-lib: RAII wrapper of the erodem C ABI (include/erodem.h)
-------------------------------------------------------------------------------
Class
    Foam::erodemEngine

Description
    Owns one erodem engine handle for the case of a mesh (its processor directory in a
    parallel run). The constructor checks the ABI version and calls erodem_engine_new, the
    destructor erodem_engine_free; every result other than ERODEM_OK becomes a FatalError
    carrying the Rust side's message.

    step() packs the fluid fields into the C structs without copies (a volVectorField's
    primitiveField() is 3*nCells contiguous doubles), runs one coupled step and unpacks the void
    fraction, K_sl and S_exp; it prints the split of the wall time (fluid, DEM, exchange) once
    per step. See docs/coupling.md.

SourceFiles
    erodemEngine.C

\*---------------------------------------------------------------------------*/

#ifndef erodemEngine_H
#define erodemEngine_H

#include "erodem.h"
#include "fvMesh.H"
#include "volFields.H"
#include "clockTime.H"

#include <string>
#include <vector>

namespace Foam
{

class erodemEngine
{
    // Private data

        const fvMesh& mesh_;

        //- The Rust engine; never null after construction
        erodem_engine* engine_;

        //- Void fraction the engine returned, applied by setVoidFraction()
        scalarField alphaNext_;

        //- Wall time between engine steps (the fluid step, writes) [s]
        clockTime fluidClock_;

        //- CPU time of the calling (fluid) thread at the end of the last
        //  engine step [s]: the fluid step's own CPU time, which the load of
        //  other processes on the machine does not inflate as it does wall time
        double fluidCpuMark_;

        //- What the other ranks sent in the last exchange (parallel runs; the engine copies
        //  it out before the next one)
        std::vector<std::vector<char>> received_;

        //- The collective all-to-all of byte buffers the engine calls in a parallel run
        //  (erodem_exchange_fn, include/erodem.h), through PstreamBuffers; never throws
        static int32_t exchange
        (
            void* ctx,
            const uint8_t* const* send,
            const size_t* sendLen,
            const uint8_t** recv,
            size_t* recvLen
        );

    // Private member functions

        //- FatalError with Rust's message unless result is ERODEM_OK
        void check(erodem_result result, const char* call) const;

        //- No copy: one handle, one owner
        erodemEngine(const erodemEngine&) = delete;
        void operator=(const erodemEngine&) = delete;

public:

    // Constructors

        //- Engine for the case of mesh (reads constant/demProperties, polyMesh)
        explicit erodemEngine(const fvMesh& mesh);

    //- Destructor: releases the handle
    ~erodemEngine();


    // Member functions

        //- Advance the particles from the current time t to t + deltaT in the fluid (U [m/s],
        //  kinematic p [m2/s2], alpha the void fraction the fluid used) and fill Ksl
        //  [kg/m3/s] and Sexp [N/m3] for the coming fluid step. rho [kg/m3], nu [m2/s].
        void step
        (
            const volVectorField& U,
            const volScalarField& p,
            const volScalarField& alpha,
            const dimensionedScalar& rho,
            const dimensionedScalar& nu,
            volScalarField& Ksl,
            volVectorField& Sexp
        );

        //- Copy the void fraction of the last step into alpha (call after ++runTime, so that
        //  alpha.oldTime() keeps the previous one for fvc::ddt(alpha))
        void setVoidFraction(volScalarField& alpha) const;

        //- Write particle state, erosion fields and restart data for the current time
        void write() const;

        //- Before the first step: restore the particle state written at timeName (its
        //  uniform/erodem/) if there is one, otherwise start fresh (the engine says which)
        void restart(const word& timeName);

        //- Figures of the last step
        erodem_info info() const;

        //- Whether the fluid's pressure term is -alpha grad p (the particles feel -V_p grad p,
        //  whose reaction is then not in Sexp) rather than -grad p; fixed for the run
        bool alphaPressure() const;
};

} // End namespace Foam

#endif
