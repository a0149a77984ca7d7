// erodem: the coupling fields and the particle engine (docs/coupling.md).
// Read if present (a restart continues them), written at write times.

if (mesh.dynamic())
{
    FatalErrorInFunction
        << "demPimpleFoam: moving or changing meshes are not supported with the"
        << " particle engine: remove constant/dynamicMeshDict or select staticFvMesh" << nl
        << exit(FatalError);
}

// UEqn.H writes the linear viscous stress itself (alpha inside the divergence):
// a model with another stress (nonlinear RAS, viscoelastic laminar) would lose it.
{
    const incompressible::turbulenceModel& model = turbulence();
    const bool linearStress =
        (
            isA<linearViscousStress<incompressible::RASModel>>(model)
         && !isA<nonlinearEddyViscosity<incompressible::RASModel>>(model)
        )
     || isA<linearViscousStress<incompressible::LESModel>>(model)
     || isA<linearViscousStress<incompressible::laminarModel>>(model);

    if (!linearStress)
    {
        FatalErrorInFunction
            << "demPimpleFoam: the turbulence model " << model.type()
            << " has a stress that is not linear-viscous; the coupled momentum"
            << " equation supports eddy-viscosity RAS and LES models and laminar"
            << " Stokes or generalisedNewtonian" << nl
            << exit(FatalError);
    }
}

// Fluid density [kg/m3] and viscosity [m2/s]: p is kinematic, the particle
// forces are not. Both from constant/transportProperties (Newtonian).
const dimensionedScalar rho("rho", dimDensity, laminarTransport);
const dimensionedScalar nu("nu", dimViscosity, laminarTransport);

Info<< "Reading coupling fields alpha, Ksl, Sexp (if present)\n" << endl;

// Void fraction alpha_f [-] (1: no particles)
volScalarField alpha
(
    IOobject
    (
        "alpha",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedScalar("alpha", dimless, 1),
    zeroGradientFvPatchScalarField::typeName
);
alpha.oldTime();    // fvc::ddt(alpha) needs the previous level from the first step

surfaceScalarField alphaf("alphaf", fvc::interpolate(alpha));
surfaceScalarField alphaPhi("alphaPhi", alphaf*phi);

// Drag coefficient K_sl [kg/m3/s]: the momentum equation gets -fvm::Sp(Ksl/rho, U)
volScalarField Ksl
(
    IOobject
    (
        "Ksl",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedScalar("Ksl", dimDensity/dimTime, 0),
    zeroGradientFvPatchScalarField::typeName
);

// Explicit momentum source S_exp [N/m3] = K_sl <v_p> + other particle forces
volVectorField Sexp
(
    IOobject
    (
        "Sexp",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedVector("Sexp", dimForce/dimVolume, Zero),
    zeroGradientFvPatchVectorField::typeName
);

// The particle engine for this case (its processor directory in parallel)
erodemEngine engine(mesh);

// The factor of the pressure term, -alphaP grad p (docs/coupling.md "Pressure"): alpha when
// the particles feel the pressure-gradient force -V_p grad p (its reaction, (1 - alpha) grad p,
// is then part of this term, face by face in the pressure equation, and not in Sexp), 1 when
// that force is off. Set with alpha in updateVoidFraction.H.
const bool alphaPressure = engine.alphaPressure();
Info<< "erodem: pressure term -" << (alphaPressure ? "alpha " : "") << "grad(p)" << nl << endl;
volScalarField alphaP("alphaP", alpha);
if (!alphaPressure)
{
    alphaP == dimensionedScalar("one", dimless, 1);
}
