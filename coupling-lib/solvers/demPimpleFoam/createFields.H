Info<< "Reading field p\n" << endl;
volScalarField p
(
    IOobject
    (
        "p",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);

Info<< "Reading field U\n" << endl;
volVectorField U
(
    IOobject
    (
        "U",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);
// erodem: U's old time level is written with U (U_0; read back by U's constructor when
// present), so that the first step after a restart has the material derivative DU/Dt
// (erodemEngine::step: (U - U.oldTime())/deltaT0 + U & grad U) the continuous run had; without
// U_0 its dU/dt part is zero there, and the virtual-mass force of that step is another.
U.oldTime().writeOpt() = IOobject::AUTO_WRITE;

#include "createPhi.H"


label pRefCell = 0;
scalar pRefValue = 0.0;
setRefCell(p, pimple.dict(), pRefCell, pRefValue);
mesh.setFluxRequired(p.name());


singlePhaseTransportModel laminarTransport(U, phi);

autoPtr<incompressible::turbulenceModel> turbulence
(
    incompressible::turbulenceModel::New(U, phi, laminarTransport)
);

#include "createMRF.H"
#include "createFvOptions.H"
#include "createCouplingFields.H"   // erodem: alpha, Ksl, Sexp, rho, engine
