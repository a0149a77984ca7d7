/*---------------------------------------------------------------------------*\
  erodem coupling-lib: deflatedPCG, a lduMatrix solver for symmetric matrices.

  Preconditioned conjugate gradients with a deflated (two-level) preconditioner
  over a piecewise-constant coarse space: "A-DEF2" of Tang, Nabben, Vuik &
  Erlangga 2009, "Comparison of two-level preconditioners derived from
  deflation, domain decomposition and multigrid methods", J. Sci. Comput. 39,
  340-370 (deflation after Nicolaides 1987 and Saad, Yeung, Erhel &
  Guyomarc'h 2000, SIAM J. Sci. Comput. 21, 1909-1926).

  Why: the coupled elbow's pressure equation lives on a pipe 35 diameters
  long with its only fixed-value boundary at the outlet. Its slowest error
  modes are smooth along the pipe; with particles the injected solid volume
  (fvc::ddt(alpha)) excites them at every step, and plain PCG+DIC needs about
  390 iterations to resolve them, GAMG's V-cycle 1000. Deflation removes the
  coarse space (the aggregates of one level of the GAMG agglomeration, a few
  hundred cells) exactly at every iteration, through a small dense
  Galerkin matrix E = Z^T A Z factorised once per solve.

  Controls (fvSolution, besides tolerance, relTol, maxIter, minIter):
      preconditioner  DIC;     // any symmetric preconditioner (default DIC)
      coarseCells     2000;    // the deflation space: the first agglomeration
                               // level with at most this many cells
  and the GAMG agglomeration controls (agglomerator, nCellsInCoarsestLevel,
  mergeLevels), shared with GAMG: the agglomeration is cached on the mesh.

  In parallel the coarse space is global: each rank's aggregates numbered from
  an offset (the gathered counts), coarseCells bounding their total, and
  E = Z^T A Z including the processor interfaces' coefficients, replicated and
  factorised on every rank; one sum of the coarse vector over the ranks per
  iteration (docs/parallel.md "The pressure solver in parallel"). With other
  coupled interfaces (cyclic, AMI) or processor agglomeration the solver runs
  as plain PCG and says so once.
  Debug switch 2 (DebugSwitches { deflatedPCG 2; }): every solve checks
  E c against Z^T A Z c through lduMatrix::Amul and prints the difference.
\*---------------------------------------------------------------------------*/

#ifndef erodemDeflatedPCG_H
#define erodemDeflatedPCG_H

#include "lduMatrix.H"

namespace Foam
{

class deflatedPCG
:
    public lduMatrix::solver
{
    //- Largest deflation space searched for in the agglomeration
    label coarseCells_;

    deflatedPCG(const deflatedPCG&) = delete;
    void operator=(const deflatedPCG&) = delete;

    //- Fine cell -> aggregate map (this rank's numbering) and this rank's
    //  number of aggregates; false when no agglomeration level has at most
    //  coarseCells aggregates over all ranks (then: plain PCG). Collective.
    bool aggregates(labelList& agg, label& nAgg) const;

public:

    TypeName("deflatedPCG");

    deflatedPCG
    (
        const word& fieldName,
        const lduMatrix& matrix,
        const FieldField<Field, scalar>& interfaceBouCoeffs,
        const FieldField<Field, scalar>& interfaceIntCoeffs,
        const lduInterfaceFieldPtrsList& interfaces,
        const dictionary& solverControls
    );

    virtual ~deflatedPCG() = default;

    virtual void readControls();

    virtual solverPerformance solve
    (
        scalarField& psi,
        const scalarField& source,
        const direction cmpt = 0
    ) const;
};

} // End namespace Foam

#endif
