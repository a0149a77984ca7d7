/*---------------------------------------------------------------------------*\
    erodem coupling-lib: RAII wrapper of the erodem C ABI
\*---------------------------------------------------------------------------*/

#include "erodemEngine.H"
#include "fvc.H"
#include "PstreamBuffers.H"
#include "UIPstream.H"
#include "UOPstream.H"

#include <chrono>
#include <ctime>
#include <iomanip>
#include <sstream>
#include <type_traits>

// The C ABI passes doubles; a volVectorField is passed in place as 3*nCells of them.
static_assert(std::is_same<Foam::scalar, double>::value, "erodem needs WM_DP (double scalars)");
static_assert(sizeof(Foam::vector) == 3*sizeof(double), "vector must be 3 packed doubles");

namespace
{
    double seconds(std::chrono::steady_clock::time_point since)
    {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
    }

    // CPU time of the calling thread [s] (POSIX CLOCK_THREAD_CPUTIME_ID)
    double threadCpuSeconds()
    {
        timespec ts;
        if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0;
        return double(ts.tv_sec) + 1e-9*double(ts.tv_nsec);
    }

    const double* cells(const Foam::volScalarField& f)
    {
        return f.primitiveField().cdata();
    }

    const double* cells(const Foam::volVectorField& f)
    {
        return reinterpret_cast<const double*>(f.primitiveField().cdata());
    }
}


void Foam::erodemEngine::check(erodem_result result, const char* call) const
{
    if (result == ERODEM_OK)
    {
        return;
    }
    // The message length first, then the message (erodem_last_error returns the full length).
    const size_t len = erodem_last_error(engine_, nullptr, 0);
    std::string message(len + 1, '\0');
    erodem_last_error(engine_, &message[0], message.size());
    message.resize(len);

    FatalErrorInFunction
        << call << " failed with " << erodem_result_name(result) << ":" << nl
        << "    " << message.c_str() << nl
        << exit(FatalError);
}


Foam::erodemEngine::erodemEngine(const fvMesh& mesh)
:
    mesh_(mesh),
    engine_(nullptr),
    alphaNext_(mesh.nCells(), 1.0),
    fluidClock_(),
    fluidCpuMark_(threadCpuSeconds())
{
    const uint32_t loaded = erodem_abi_version();
    if (loaded != ERODEM_ABI_VERSION)
    {
        FatalErrorInFunction
            << "liberodem.so implements erodem ABI version " << label(loaded)
            << " but this solver was compiled against version " << ERODEM_ABI_VERSION
            << " (coupling-lib/include/erodem.h)." << nl
            << "    Rebuild both with coupling-lib/Allwmake." << nl
            << exit(FatalError);
    }

    // For a decomposed run, time().path() is the processor directory.
    const fileName caseDir(mesh.time().path());
    if (Pstream::parRun())
    {
        erodem_parallel par;
        par.rank = uint32_t(Pstream::myProcNo());
        par.n_ranks = uint32_t(Pstream::nProcs());
        par.exchange = &erodemEngine::exchange;
        par.ctx = this;
        check(erodem_engine_new_parallel(caseDir.c_str(), &par, &engine_), "erodem_engine_new_parallel");
    }
    else
    {
        check(erodem_engine_new(caseDir.c_str(), &engine_), "erodem_engine_new");
    }

    const erodem_info figures = info();
    if (figures.n_cells != size_t(mesh.nCells()))
    {
        FatalErrorInFunction
            << "erodem read " << label(figures.n_cells) << " cells from " << caseDir
            << "/constant/polyMesh but the solver's mesh has " << mesh.nCells() << nl
            << exit(FatalError);
    }
    Info<< "erodem: engine for " << caseDir << " (ABI version " << label(loaded)
        << ", " << mesh.nCells() << " cells, "
        << label(figures.n_particles) << " particles)" << nl << endl;
    if (Pstream::parRun())
    {
        // How the ranks share the particles (replicated or decomposed) is the engine's
        // own line (`erodem: particles replicated|decomposed ...`, on stderr).
        Info<< "erodem: parallel run on " << Pstream::nProcs() << " ranks: the fluid is"
            << " decomposed; the particles as the engine's line says"
            << " (docs/parallel.md); rank 0 writes the particle output" << nl << endl;
    }
}


int32_t Foam::erodemEngine::exchange
(
    void* ctx,
    const uint8_t* const* send,
    const size_t* sendLen,
    const uint8_t** recv,
    size_t* recvLen
)
{
    // No exception may unwind into the Rust caller.
    try
    {
        erodemEngine& self = *static_cast<erodemEngine*>(ctx);
        const label nProcs = Pstream::nProcs();
        PstreamBuffers buffers(Pstream::commsTypes::nonBlocking);
        for (label k = 0; k < nProcs; ++k)
        {
            UOPstream os(k, buffers);
            const uint64_t len = sendLen[k];
            os.write(reinterpret_cast<const char*>(&len), sizeof(len));
            if (len)
            {
                os.write(reinterpret_cast<const char*>(send[k]), std::streamsize(len));
            }
        }
        buffers.finishedSends();
        self.received_.resize(nProcs);
        for (label r = 0; r < nProcs; ++r)
        {
            UIPstream is(r, buffers);
            uint64_t len = 0;
            is.read(reinterpret_cast<char*>(&len), sizeof(len));
            std::vector<char>& into = self.received_[r];
            into.resize(len);
            if (len)
            {
                is.read(into.data(), std::streamsize(len));
            }
            recv[r] = reinterpret_cast<const uint8_t*>(into.data());
            recvLen[r] = size_t(len);
        }
        return 0;
    }
    catch (...)
    {
        return -1;
    }
}


Foam::erodemEngine::~erodemEngine()
{
    erodem_engine_free(engine_);
}


void Foam::erodemEngine::step
(
    const volVectorField& U,
    const volScalarField& p,
    const volScalarField& alpha,
    const dimensionedScalar& rho,
    const dimensionedScalar& nu,
    volScalarField& Ksl,
    volVectorField& Sexp
)
{
    const double fluidSeconds = fluidClock_.timeIncrement();
    const double fluidCpu = threadCpuSeconds() - fluidCpuMark_;
    const auto fieldsStart = std::chrono::steady_clock::now();

    // Fluid quantities the particle forces need (kinematic, as the solver's p).
    const Time& runTime = mesh_.time();
    const volVectorField gradP(fvc::grad(p));
    const volTensorField gradU(fvc::grad(U));
    // curl U = 2 skew(grad U) as a vector (what fvc::curl does, without a second gradient)
    const volVectorField curlU(2.0*(*skew(gradU)));
    // Material derivative over the last step; U.oldTime() is still the previous time level
    // here (before ++runTime), and deltaT0 is the step that led to U. Zero at the first step;
    // after a restart, U_0 as demPimpleFoam wrote it (createFields.H), as in the continuous run.
    const volVectorField DUDt((U - U.oldTime())/runTime.deltaT0() + (U & gradU));
    const double fieldsSeconds = seconds(fieldsStart);

    const auto packStart = std::chrono::steady_clock::now();
    const size_t n = size_t(mesh_.nCells());
    erodem_fluid_in in;
    in.n_cells = n;
    in.U = cells(U);                in.U_len = 3*n;
    in.p = cells(p);                in.p_len = n;
    in.gradP = cells(gradP);        in.gradP_len = 3*n;
    in.curlU = cells(curlU);        in.curlU_len = 3*n;
    in.DUDt = cells(DUDt);          in.DUDt_len = 3*n;
    in.alpha = cells(alpha);        in.alpha_len = n;
    in.rho = rho.value();
    in.nu = nu.value();

    // Outputs straight into the fields' storage (written only on success).
    erodem_coupling_out out;
    out.alpha = alphaNext_.data();  out.alpha_len = n;
    out.Ksl = Ksl.primitiveFieldRef().data();  out.Ksl_len = n;
    out.Sexp = reinterpret_cast<double*>(Sexp.primitiveFieldRef().data());
    out.Sexp_len = 3*n;
    double packSeconds = seconds(packStart);

    check
    (
        erodem_engine_step(engine_, runTime.value(), runTime.deltaTValue(), &in, &out),
        "erodem_engine_step"
    );

    const auto unpackStart = std::chrono::steady_clock::now();
    Ksl.correctBoundaryConditions();
    Sexp.correctBoundaryConditions();
    packSeconds += seconds(unpackStart);

    const erodem_info figures = info();
    const double exchange = packSeconds + figures.exchange_seconds;
    const double total = fluidSeconds + fieldsSeconds + exchange + figures.dem_seconds;
    // In a parallel run the wait on the other ranks is part of the engine's call.
    const double dem = figures.dem_seconds - figures.comm_seconds;
    std::ostringstream split;
    split.setf(std::ios::fixed);
    split.precision(4);
    split
        << "erodem: t = " << std::setprecision(6) << std::scientific << figures.time
        << " s, particles " << figures.n_particles
        << std::fixed << std::setprecision(4)
        << ", wall s: fluid " << fluidSeconds
        << " (cpu " << fluidCpu << ")"
        << ", DEM " << dem;
    if (figures.n_ranks > 1)
    {
        // Slowest rank's wait on the others: what the decomposition costs the particles.
        split
            << ", ranks " << figures.n_ranks
            << " (wait " << returnReduce(figures.comm_seconds, maxOp<scalar>()) << ")";
    }
    split
        << ", exchange " << exchange
        << " (" << std::setprecision(2) << (total > 0 ? 100.0*exchange/total : 0.0) << "%)"
        << std::setprecision(4) << ", coupling fields " << fieldsSeconds
        << ", DEM share " << std::setprecision(1)
        << (total > 0 ? 100.0*dem/total : 0.0) << "%";
    Info<< split.str().c_str() << endl;

    fluidClock_.timeIncrement();
    fluidCpuMark_ = threadCpuSeconds();
}


void Foam::erodemEngine::setVoidFraction(volScalarField& alpha) const
{
    alpha.primitiveFieldRef() = alphaNext_;
    alpha.correctBoundaryConditions();
}


void Foam::erodemEngine::write() const
{
    check
    (
        erodem_engine_write(engine_, mesh_.time().timeName().c_str()),
        "erodem_engine_write"
    );
}


void Foam::erodemEngine::restart(const word& timeName)
{
    check
    (
        erodem_engine_restart(engine_, timeName.c_str()),
        "erodem_engine_restart"
    );
    Info<< "erodem: particle state at time " << timeName << ": "
        << label(info().n_particles) << " particles" << nl << endl;
}


erodem_info Foam::erodemEngine::info() const
{
    erodem_info figures;
    check(erodem_engine_info(engine_, &figures), "erodem_engine_info");
    return figures;
}


bool Foam::erodemEngine::alphaPressure() const
{
    return info().alpha_pressure != 0;
}
