// Solve the Momentum equation

MRF.correctBoundaryVelocity(U);

// erodem: volume-averaged (alpha) momentum with the particle sources. The
// stress term is turbulence->divDevReff(U) (linearViscousStress) with alpha
// inside the divergence; the scheme names are pimpleFoam's, so the case's
// fvSchemes work unchanged.
const volScalarField alphaNuEff("alphaNuEff", alpha*turbulence->nuEff());

tmp<fvVectorMatrix> tUEqn
(
    fvm::ddt(alpha, U) + fvm::div(alphaPhi, U, "div(phi,U)")
  + MRF.DDt(alpha, U)
  + (
      - fvc::div
        (
            alphaNuEff*dev2(T(fvc::grad(U))),
            "div((nuEff*dev2(T(grad(U)))))"
        )
      - fvm::laplacian(alphaNuEff, U, "laplacian(nuEff,U)")
    )
 ==
    fvOptions(U)
  - fvm::Sp(Ksl/rho, U) + Sexp/rho      // erodem: drag semi-implicit [1/s], rest [m/s2]
);
fvVectorMatrix& UEqn = tUEqn.ref();

UEqn.relax();

fvOptions.constrain(UEqn);

if (pimple.momentumPredictor())
{
    solve(UEqn == -alphaP*fvc::grad(p));  // erodem: -alpha grad p (createCouplingFields.H)

    fvOptions.correct(U);
}
