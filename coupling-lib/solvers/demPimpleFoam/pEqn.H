volScalarField rAU(1.0/UEqn.A());
volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p));
surfaceScalarField phiHbyA
(
    "phiHbyA",
    fvc::flux(HbyA)
  + MRF.zeroFilter(fvc::interpolate(rAU)*fvc::ddtCorr(U, phi, Uf))
);

MRF.makeRelative(phiHbyA);

if (p.needReference())
{
    fvc::makeRelative(phiHbyA, U);
    adjustPhi(phiHbyA, U, p);
    fvc::makeAbsolute(phiHbyA, U);
}

tmp<volScalarField> rAtU(rAU);

if (pimple.consistent())
{
    rAtU = 1.0/max(1.0/rAU - UEqn.H1(), 0.1/rAU);
    phiHbyA +=
        fvc::interpolate(alphaP*(rAtU() - rAU))*fvc::snGrad(p)*mesh.magSf();
    HbyA -= (rAU - rAtU())*alphaP*fvc::grad(p);
}

// erodem: the pressure term is -alphaP grad p (createCouplingFields.H): its face coefficient
// interpolate(alphaP rAtU) in the flux, alphaP rAtU in the cell velocity, so that the two agree
// as in pimpleFoam (Rhie-Chow) whatever alphaP is
const volScalarField rAtUp("rAtUp", alphaP*rAtU());
const surfaceScalarField rAtUpf("rAtUpf", fvc::interpolate(rAtUp));

if (pimple.nCorrPISO() <= 1)
{
    tUEqn.clear();
}

// Update the pressure BCs to ensure flux consistency
constrainPressure(p, U, phiHbyA, rAtUp, MRF);

// Non-orthogonal pressure corrector loop
while (pimple.correctNonOrthogonal())
{
    // erodem: continuity of the volume-averaged flux alpha_f phi
    fvScalarMatrix pEqn
    (
        fvm::laplacian(alphaf*rAtUpf, p)
     == fvc::ddt(alpha) + fvc::div(alphaf*phiHbyA)
    );

    pEqn.setReference(pRefCell, pRefValue);

    pEqn.solve(mesh.solver(p.select(pimple.finalInnerIter())));

    if (pimple.finalNonOrthogonalIter())
    {
        phi = phiHbyA - pEqn.flux()/alphaf;
        alphaPhi = alphaf*phi;          // erodem
    }
}

#include "alphaContinuityErrs.H"        // erodem: ddt(alpha) + div(alphaPhi)

// Explicitly relax pressure for momentum corrector
p.relax();

U = HbyA - rAtUp*fvc::grad(p);
U.correctBoundaryConditions();
fvOptions.correct(U);

// Correct Uf if the mesh is moving
fvc::correctUf(Uf, U, phi);

// Make the fluxes relative to the mesh motion
fvc::makeRelative(phi, U);
