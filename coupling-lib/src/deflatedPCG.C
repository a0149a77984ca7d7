/*---------------------------------------------------------------------------*\
  erodem coupling-lib: deflatedPCG (see deflatedPCG.H for the method and why).

  Algorithm: PCG with the two-level "A-DEF2" preconditioner of Tang, Nabben,
  Vuik & Erlangga (2009), Z the piecewise-constant aggregate basis,
  E = Z^T A Z, Q = Z E^-1 Z^T, M^-1 the smoothing preconditioner (DIC):
      x0 = x + Q (b - A x)                      (then Z^T r0 = 0)
      z  = M^-1 r + Q (r - A M^-1 r)            (= (P^T M^-1 + Q) r)
  and PCG's own recurrences otherwise. Why this form: the projected variant
  (Saad et al. 2000, "DEF1/DEF2": p -= Q A z) iterates on a singular
  operator, and on the coarse elbow from rest it diverged once the residual
  reached round-off (normalised 1e-10: from 1 to 1.3e4 in 5000 iterations);
  A-DEF2 is non-singular and Tang et al. found it the robust one under
  rounding and inexact coarse solves. It costs the same: one extra Amul and
  one coarse solve per iteration.
  r stays the true residual b - A x, so the convergence test and the
  normalised residual are PCG's own (lduMatrix::solver::normFactor of the
  incoming psi): tolerances mean what they mean for PCG.

  In parallel Z is block-diagonal over the ranks (aggregates never cross a
  processor face) and E, its envelope and its factor are the same on every
  rank: assembled from every rank's contributions (processor-interface faces
  included) by one sum over the ranks per solve; the coarse correction sums
  Z^T y over the ranks once per iteration and solves on every rank. With one
  rank every such sum is a no-op: the serial path.

  E is symmetric and definite (negative definite for OpenFOAM's Laplacian),
  so it is factorised as L D L^T without pivoting, in envelope storage after
  a reverse Cuthill-McKee renumbering of the aggregates (the pipe's aggregate
  graph is nearly one-dimensional: a narrow envelope).
\*---------------------------------------------------------------------------*/

#include "deflatedPCG.H"
#include "GAMGAgglomeration.H"
#include "PrecisionAdaptor.H"
#include "clockValue.H"
#include "processorLduInterface.H"

#include <algorithm>
#include <cmath>
#include <vector>

namespace Foam
{
    defineTypeNameAndDebug(deflatedPCG, 0);

    lduMatrix::solver::addsymMatrixConstructorToTable<deflatedPCG>
        addDeflatedPCGSymMatrixConstructorToTable_;
}


namespace
{

using Foam::label;
using Foam::scalar;

// Sparse symmetric coarse matrix E = Z^T A Z in envelope (profile) storage,
// rows renumbered by reverse Cuthill-McKee so that the envelope of the
// pipe's aggregate graph stays narrow, factorised in place as L D L^T
// (unit L below the diagonal, D on it; no fill outside the envelope).
struct CoarseMatrix
{
    label n = 0;
    std::vector<label> perm;        // aggregate -> row
    std::vector<label> first;       // row -> first column of its envelope
    std::vector<size_t> start;      // row -> offset of its first column in a
    std::vector<scalar> a;

    // The aggregate graph (lower-upper pairs, I != J) fixes the ordering
    // and the envelope.
    void build(label n_, const std::vector<std::pair<label, label>>& edges)
    {
        n = n_;
        std::vector<std::vector<label>> adj(n);
        for (const auto& e : edges)
        {
            adj[e.first].push_back(e.second);
            adj[e.second].push_back(e.first);
        }
        for (auto& v : adj)
        {
            std::sort(v.begin(), v.end());
            v.erase(std::unique(v.begin(), v.end()), v.end());
        }
        // Reverse Cuthill-McKee, each component from a pseudo-peripheral
        // node (the last node of a breadth-first search, repeated twice)
        std::vector<label> order;
        order.reserve(n);
        std::vector<char> seen(n, 0);
        std::vector<label> level(n, -1);
        auto bfsLast = [&](label s)
        {
            std::vector<label> q{s};
            std::fill(level.begin(), level.end(), -1);
            level[s] = 0;
            for (size_t h = 0; h < q.size(); ++h)
                for (label w : adj[q[h]])
                    if (level[w] < 0) { level[w] = level[q[h]] + 1; q.push_back(w); }
            return q.back();
        };
        for (label s0 = 0; s0 < n; ++s0)
        {
            if (seen[s0]) continue;
            const label s = bfsLast(bfsLast(s0));
            const size_t head = order.size();
            order.push_back(s);
            seen[s] = 1;
            for (size_t h = head; h < order.size(); ++h)
            {
                std::vector<label> nb;
                for (label w : adj[order[h]]) if (!seen[w]) nb.push_back(w);
                std::sort(nb.begin(), nb.end(), [&](label x, label y)
                    { return adj[x].size() < adj[y].size()
                          || (adj[x].size() == adj[y].size() && x < y); });
                for (label w : nb) { seen[w] = 1; order.push_back(w); }
            }
        }
        std::reverse(order.begin(), order.end());
        perm.assign(n, 0);
        for (label r = 0; r < n; ++r) perm[order[r]] = r;

        first.assign(n, 0);
        for (label r = 0; r < n; ++r) first[r] = r;
        for (label I = 0; I < n; ++I)
            for (label J : adj[I])
            {
                const label r = perm[I], c = perm[J];
                if (c < r) first[r] = std::min(first[r], c);
            }
        start.assign(n + 1, 0);
        for (label r = 0; r < n; ++r) start[r + 1] = start[r] + (r - first[r] + 1);
        a.assign(start[n], 0.0);
    }

    size_t nonZeros() const { return a.size(); }

    scalar& at(label r, label c) { return a[start[r] + (c - first[r])]; }

    // Offset of E_IJ (aggregate numbers) in a
    size_t slot(label I, label J) const
    {
        label r = perm[I], c = perm[J];
        if (c > r) std::swap(r, c);
        return start[r] + (c - first[r]);
    }

    // Returns false on a zero or non-finite pivot (a singular coarse matrix)
    bool factorise()
    {
        std::vector<scalar> v(n);
        for (label j = 0; j < n; ++j)
        {
            // Row j: L_jk for k in [first_j, j), then D_j
            const label fj = first[j];
            for (label k = fj; k < j; ++k)
            {
                scalar s = at(j, k);
                const label lo = std::max(fj, first[k]);
                for (label m = lo; m < k; ++m) s -= v[m]*at(k, m);
                v[k] = s;                          // L_jk D_k
                at(j, k) = s/at(k, k);
            }
            scalar d = at(j, j);
            for (label k = fj; k < j; ++k) d -= at(j, k)*v[k];
            if (!(std::abs(d) > 0) || !std::isfinite(d)) return false;
            at(j, j) = d;
        }
        return true;
    }

    // x := E^-1 x (x indexed by aggregate)
    void solve(std::vector<scalar>& x, std::vector<scalar>& y) const
    {
        y.resize(n);
        for (label I = 0; I < n; ++I) y[perm[I]] = x[I];
        for (label r = 0; r < n; ++r)
        {
            const scalar* row = &a[start[r]] - first[r];
            scalar s = y[r];
            for (label c = first[r]; c < r; ++c) s -= row[c]*y[c];
            y[r] = s;
        }
        for (label r = 0; r < n; ++r) y[r] /= a[start[r] + (r - first[r])];
        for (label r = n - 1; r >= 0; --r)
        {
            const scalar* row = &a[start[r]] - first[r];
            const scalar yr = y[r];
            for (label c = first[r]; c < r; ++c) y[c] -= row[c]*yr;
        }
        for (label I = 0; I < n; ++I) x[I] = y[perm[I]];
    }
};

// What depends only on the mesh, the agglomeration and coarseCells: the aggregates (numbered
// over all ranks), the coarse matrix's ordering and envelope, and where each cell's diagonal,
// each face's coefficient and each processor-interface face's coefficient land in it. Built
// at the first solve and reused while the key matches on every rank (the solver object itself
// lives for one solve only).
struct Structure
{
    const void* mesh = nullptr;
    label nCells = -1, nFaces = -1, coarseCells = -1;
    bool deflate = false;
    // Other coupled interfaces than processor ones (cyclic, AMI): no deflation
    bool otherCoupled = false;
    Foam::labelList agg;            // cell -> global aggregate (this rank's offset added)
    label nAgg = 0;                 // aggregates over all ranks: E's size
    label nLocal = 0, offset = 0;   // this rank's aggregates: offset .. offset + nLocal
    CoarseMatrix E;
    std::vector<size_t> cellSlot, faceSlot;
    // Per processor interface (its index in the interface list): the slot of E_IJ of each
    // face, I this side's aggregate, J the neighbour's
    std::vector<std::pair<label, std::vector<size_t>>> interfaceSlot;

    bool matches(const void* m, label nc, label nf, label cc) const
    {
        return m == mesh && nc == nCells && nf == nFaces && cc == coarseCells;
    }
};

// v := the sum of v over all ranks, the same bits on every rank (OpenFOAM's reduce: a gather to
// the master, in a fixed order, and a scatter of its result). Nothing to do in a serial run or
// on one rank, so that the parallel path on one rank is the serial one bit for bit.
void sumOverRanks(std::vector<scalar>& v, label comm)
{
    if (!Foam::Pstream::parRun() || Foam::Pstream::nProcs(comm) < 2) return;
    Foam::scalarField f(v.size());
    std::copy(v.begin(), v.end(), f.begin());
    Foam::reduce(f, Foam::sumOp<Foam::scalarField>(), Foam::Pstream::msgType(), comm);
    std::copy(f.begin(), f.end(), v.begin());
}

} // End anonymous namespace


Foam::deflatedPCG::deflatedPCG
(
    const word& fieldName,
    const lduMatrix& matrix,
    const FieldField<Field, scalar>& interfaceBouCoeffs,
    const FieldField<Field, scalar>& interfaceIntCoeffs,
    const lduInterfaceFieldPtrsList& interfaces,
    const dictionary& solverControls
)
:
    lduMatrix::solver
    (
        fieldName,
        matrix,
        interfaceBouCoeffs,
        interfaceIntCoeffs,
        interfaces,
        solverControls
    ),
    coarseCells_(2000)
{
    readControls();
}


void Foam::deflatedPCG::readControls()
{
    lduMatrix::solver::readControls();
    coarseCells_ = controlDict_.lookupOrDefault<label>("coarseCells", 2000);
    if (coarseCells_ < 1 || coarseCells_ > 100000)
    {
        FatalIOErrorInFunction(controlDict_)
            << "deflatedPCG for " << fieldName_ << ": coarseCells "
            << coarseCells_ << " is outside 1..100000"
            << exit(FatalIOError);
    }
}


bool Foam::deflatedPCG::aggregates(labelList& agg, label& nAgg) const
{
    const GAMGAgglomeration& agglom =
        GAMGAgglomeration::New(matrix_, controlDict_);
    const label comm = matrix_.mesh().comm();

    const label nCells = matrix_.diag().size();
    agg.setSize(nCells);
    forAll(agg, i) agg[i] = i;
    nAgg = nCells;

    // coarseCells bounds the aggregates of all ranks together (the coarse matrix is global);
    // the agglomeration's levels are the same on every rank (GAMGAgglomeration decides with
    // reduced counts), so every rank stops at the same level
    label nTotal = returnReduce(nAgg, sumOp<label>(), Pstream::msgType(), comm);
    for (label level = 0; level < agglom.size(); ++level)
    {
        if (nTotal <= coarseCells_) break;
        if (!agglom.hasMeshLevel(level + 1) && level + 1 < agglom.size())
        {
            return false;     // processor agglomeration: not supported
        }
        const labelField& restrict = agglom.restrictAddressing(level);
        forAll(agg, i) agg[i] = restrict[agg[i]];
        nAgg = agglom.nCells(level);
        nTotal = returnReduce(nAgg, sumOp<label>(), Pstream::msgType(), comm);
    }
    return nTotal <= coarseCells_ && nTotal >= 1;
}


Foam::solverPerformance Foam::deflatedPCG::solve
(
    scalarField& psi_s,
    const scalarField& source_s,
    const direction cmpt
) const
{
    PrecisionAdaptor<solveScalar, scalar> tpsi(psi_s);
    solveScalarField& psi = tpsi.ref();
    ConstPrecisionAdaptor<solveScalar, scalar> tsource(source_s);
    const solveScalarField& source = tsource();

    solverPerformance solverPerf
    (
        lduMatrix::preconditioner::getName(controlDict_) + typeName,
        fieldName_
    );

    const label nCells = psi.size();

    solveScalarField pA(nCells, 0);
    solveScalarField wA(nCells);
    solveScalarField zA(nCells);

    // --- Initial residual and PCG's normalisation, from the incoming psi
    matrix_.Amul(wA, psi, interfaceBouCoeffs_, interfaces_, cmpt);
    solveScalarField rA(source - wA);
    // As PCG does (v1912 passes false here too): the residual field function object sees
    // the residual also when the solve returns at once
    matrix().setResidualField
    (
        ConstPrecisionAdaptor<scalar, solveScalar>(rA)(),
        fieldName_,
        false
    );
    const solveScalar normFactor = this->normFactor(psi, source, wA, pA);

    solverPerf.initialResidual() = gSumMag(rA, matrix().mesh().comm())/normFactor;
    solverPerf.finalResidual() = solverPerf.initialResidual();

    if (minIter_ <= 0 && solverPerf.checkConvergence(tolerance_, relTol_))
    {
        return solverPerf;
    }

    // --- The deflation space, over all ranks (see the header). Every step below that talks
    // to the other ranks is taken by all of them: the decisions are reduced.
    const label comm = matrix_.mesh().comm();
    const label tag = Pstream::msgType();
    static Structure st;
    const clockValue setupStart(true);
    const label nFaces = matrix_.upper().size();
    const void* meshKey = &matrix_.lduAddr();
    bool rebuild = !st.matches(meshKey, nCells, nFaces, coarseCells_);
    reduce(rebuild, orOp<bool>(), tag, comm);
    if (rebuild)
    {
        st = Structure();
        st.mesh = meshKey;
        st.nCells = nCells;
        st.nFaces = nFaces;
        st.coarseCells = coarseCells_;
        forAll(interfaces_, i)
        {
            if
            (
                interfaces_.set(i)
             && !isA<processorLduInterface>(interfaces_[i].interface())
            )
            {
                st.otherCoupled = true;
            }
        }
        reduce(st.otherCoupled, orOp<bool>(), tag, comm);
        // The agglomeration is collective: built on every rank whatever the interfaces
        const bool haveLevel = aggregates(st.agg, st.nLocal);
        st.deflate = haveLevel && !st.otherCoupled;
    }
    if (rebuild && st.deflate)
    {
        // Global aggregate numbers: this rank's offset from the gathered counts
        labelList counts(Pstream::nProcs(comm), 0);
        counts[Pstream::myProcNo(comm)] = st.nLocal;
        Pstream::gatherList(counts, tag, comm);
        Pstream::scatterList(counts, tag, comm);
        st.offset = 0;
        for (label k = 0; k < Pstream::myProcNo(comm); ++k) st.offset += counts[k];
        st.nAgg = sum(counts);
        forAll(st.agg, i) st.agg[i] += st.offset;

        // The neighbour's aggregate of each processor-interface face (an interface swap of
        // the global aggregate numbers, as GAMG swaps its restriction maps)
        List<labelList> nbrAgg(interfaces_.size());
        forAll(interfaces_, i)
        {
            if (interfaces_.set(i))
            {
                interfaces_[i].interface().initInternalFieldTransfer
                (
                    Pstream::commsTypes::nonBlocking,
                    st.agg
                );
            }
        }
        if (Pstream::parRun()) Pstream::waitRequests();
        forAll(interfaces_, i)
        {
            if (interfaces_.set(i))
            {
                nbrAgg[i] = interfaces_[i].interface().internalFieldTransfer
                (
                    Pstream::commsTypes::nonBlocking,
                    st.agg
                );
            }
        }

        // The aggregate graph: this rank's edges, then all ranks' (every rank builds the
        // same coarse matrix structure from the same sorted edge list)
        const labelUList& l = matrix_.lduAddr().lowerAddr();
        const labelUList& u = matrix_.lduAddr().upperAddr();
        std::vector<std::pair<label, label>> edges;
        edges.reserve(nFaces/8);
        for (label f = 0; f < nFaces; ++f)
        {
            const label I = st.agg[l[f]], J = st.agg[u[f]];
            if (I != J) edges.emplace_back(std::min(I, J), std::max(I, J));
        }
        forAll(interfaces_, i)
        {
            if (!interfaces_.set(i)) continue;
            const labelUList& fc = interfaces_[i].interface().faceCells();
            forAll(fc, f)
            {
                const label I = st.agg[fc[f]], J = nbrAgg[i][f];
                edges.emplace_back(std::min(I, J), std::max(I, J));
            }
        }
        std::sort(edges.begin(), edges.end());
        edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
        if (Pstream::parRun() && Pstream::nProcs(comm) > 1)
        {
            List<List<labelPair>> all(Pstream::nProcs(comm));
            List<labelPair>& mine = all[Pstream::myProcNo(comm)];
            mine.setSize(edges.size());
            forAll(mine, e) mine[e] = labelPair(edges[e].first, edges[e].second);
            Pstream::gatherList(all, tag, comm);
            Pstream::scatterList(all, tag, comm);
            edges.clear();
            for (const List<labelPair>& r : all)
                for (const labelPair& e : r) edges.emplace_back(e.first(), e.second());
            std::sort(edges.begin(), edges.end());
            edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
        }
        st.E.build(st.nAgg, edges);
        st.cellSlot.resize(nCells);
        for (label i = 0; i < nCells; ++i)
        {
            st.cellSlot[i] = st.E.slot(st.agg[i], st.agg[i]);
        }
        st.faceSlot.resize(nFaces);
        for (label f = 0; f < nFaces; ++f)
        {
            st.faceSlot[f] = st.E.slot(st.agg[l[f]], st.agg[u[f]]);
        }
        forAll(interfaces_, i)
        {
            if (!interfaces_.set(i)) continue;
            const labelUList& fc = interfaces_[i].interface().faceCells();
            std::vector<size_t> slots(fc.size());
            forAll(fc, f) slots[f] = st.E.slot(st.agg[fc[f]], nbrAgg[i][f]);
            st.interfaceSlot.emplace_back(i, std::move(slots));
        }

        Info<< "deflatedPCG for " << fieldName_ << ": coarse space of " << st.nAgg
            << " aggregates";
        if (Pstream::parRun())
        {
            // (the list as OpenFOAM writes it, one line up to 10 ranks; beyond, min and max)
            Info<< " over " << Pstream::nProcs(comm) << " ranks (per rank ";
            if (counts.size() <= 10) Info<< counts;
            else Info<< min(counts) << " to " << max(counts);
            Info<< ", " << returnReduce(label(st.interfaceSlot.size()),
                   sumOp<label>(), tag, comm)
                << " processor interfaces), deflating in parallel";
        }
        Info<< "; envelope " << st.E.nonZeros() << endl;
    }
    const bool deflate = st.deflate;
    const labelList& agg = st.agg;
    const label nAgg = deflate ? st.nAgg : 0;
    CoarseMatrix& E = st.E;

    if (deflate)
    {
        // E = Z^T A Z: each diagonal into its aggregate's diagonal, each face's A_lu and
        // A_ul (symmetric) into E_IJ and E_JI, i.e. twice into E_II when I == J; each
        // processor-interface face's A_IJ = -interfaceBouCoeffs (lduMatrix::Amul subtracts
        // coeff * neighbour value) half from each side, so that E stays symmetric even where
        // the two sides' coefficients differ in the last bit; then summed over the ranks
        std::fill(E.a.begin(), E.a.end(), 0.0);
        const scalarField& diag = matrix_.diag();
        const scalarField& upper = matrix_.upper();
        const labelUList& l = matrix_.lduAddr().lowerAddr();
        const labelUList& u = matrix_.lduAddr().upperAddr();
        forAll(diag, i) E.a[st.cellSlot[i]] += diag[i];
        forAll(upper, f)
        {
            E.a[st.faceSlot[f]] += (agg[l[f]] == agg[u[f]] ? 2 : 1)*upper[f];
        }
        for (const auto& is : st.interfaceSlot)
        {
            const scalarField& bou = interfaceBouCoeffs_[is.first];
            forAll(bou, f) E.a[is.second[f]] -= 0.5*bou[f];
        }
        sumOverRanks(E.a, comm);
        if (debug > 1)
        {
            // E c against Z^T A Z c through lduMatrix::Amul (interfaces included), for a
            // smooth coarse vector c: the Galerkin matrix is what it claims to be
            std::vector<label> row(nAgg);
            for (label I = 0; I < nAgg; ++I) row[E.perm[I]] = I;
            std::vector<scalar> c(nAgg), Ec(nAgg, 0.0), ZAZc(nAgg, 0.0);
            for (label I = 0; I < nAgg; ++I) c[I] = std::sin(1.0 + 0.37*I);
            for (label r = 0; r < nAgg; ++r)
            {
                for (label k = E.first[r]; k <= r; ++k)
                {
                    const scalar e = E.a[E.start[r] + (k - E.first[r])];
                    Ec[row[r]] += e*c[row[k]];
                    if (k != r) Ec[row[k]] += e*c[row[r]];
                }
            }
            solveScalarField v(nCells), w(nCells);
            forAll(v, i) v[i] = c[agg[i]];
            matrix_.Amul(w, v, interfaceBouCoeffs_, interfaces_, cmpt);
            forAll(w, i) ZAZc[agg[i]] += w[i];
            sumOverRanks(ZAZc, comm);
            scalar dmax = 0, emax = 0;
            for (label I = 0; I < nAgg; ++I)
            {
                dmax = std::max(dmax, std::abs(Ec[I] - ZAZc[I]));
                emax = std::max(emax, std::abs(Ec[I]));
            }
            Info<< "deflatedPCG for " << fieldName_ << ": |E c - Z^T A Z c| / |E c| = "
                << dmax/emax << " (max norms)" << endl;
        }
        if (!E.factorise())
        {
            FatalErrorInFunction
                << "deflatedPCG for " << fieldName_ << ": the coarse matrix"
                << " of " << nAgg << " aggregates is singular; the matrix is"
                << " not definite (use PCG)" << exit(FatalError);
        }
    }
    else
    {
        static bool warned = false;
        if (!warned)
        {
            warned = true;
            WarningInFunction
                << "deflatedPCG for " << fieldName_ << ": no deflation ("
                << (st.otherCoupled
                    ? "coupled interfaces other than processor ones"
                    : "no agglomeration level with at most coarseCells cells")
                << "); running as plain PCG" << endl;
        }
    }

    if (debug)
    {
        Info<< "deflatedPCG: " << fieldName_ << " " << nAgg
            << " aggregates, envelope " << E.nonZeros()
            << ", coarse set-up " << double(setupStart.elapsed())
            << " s" << endl;
    }

    std::vector<scalar> mu(deflate ? nAgg : 0), work;

    // v += Z E^-1 Z^T y: the coarse-space correction Q y
    // (Z^T y: each rank fills its own aggregates' entries, then one sum over the ranks gives
    // every rank the whole coarse right-hand side: each entry is one rank's sum plus zeros, so
    // exact; every rank then solves with its copy of E and keeps its own aggregates' part)
    auto coarseCorrect = [&](solveScalarField& v, const solveScalarField& y)
    {
        std::fill(mu.begin(), mu.end(), 0.0);
        forAll(y, i) mu[agg[i]] += y[i];
        sumOverRanks(mu, comm);
        E.solve(mu, work);
        forAll(v, i) v[i] += mu[agg[i]];
    };

    // --- x0 = x + Q r, then r = b - A x0 (Z^T r0 = 0)
    if (deflate)
    {
        coarseCorrect(psi, rA);
        matrix_.Amul(wA, psi, interfaceBouCoeffs_, interfaces_, cmpt);
        rA = source - wA;
    }

    autoPtr<lduMatrix::preconditioner> preconPtr =
        lduMatrix::preconditioner::New(*this, controlDict_);

    solveScalar wArA = solverPerf.great_;
    solveScalar wArAold = wArA;

    do
    {
        wArAold = wArA;

        // z = M^-1 r, then with deflation z += Q (r - A z): the A-DEF2
        // preconditioner P^T M^-1 + Q
        preconPtr->precondition(zA, rA, cmpt);
        if (deflate)
        {
            matrix_.Amul(wA, zA, interfaceBouCoeffs_, interfaces_, cmpt);
            forAll(wA, i) wA[i] = rA[i] - wA[i];
            coarseCorrect(zA, wA);
        }
        wArA = gSumProd(zA, rA, matrix().mesh().comm());

        if (solverPerf.nIterations() == 0)
        {
            pA = zA;
        }
        else
        {
            const solveScalar beta = wArA/wArAold;
            forAll(pA, i) pA[i] = zA[i] + beta*pA[i];
        }

        // w = A p
        matrix_.Amul(wA, pA, interfaceBouCoeffs_, interfaces_, cmpt);
        const solveScalar wApA = gSumProd(wA, pA, matrix().mesh().comm());

        if (solverPerf.checkSingularity(mag(wApA)/normFactor)) break;

        const solveScalar alpha = wArA/wApA;
        forAll(pA, i)
        {
            psi[i] += alpha*pA[i];
            rA[i] -= alpha*wA[i];
        }

        solverPerf.finalResidual() =
            gSumMag(rA, matrix().mesh().comm())/normFactor;

    } while
    (
        (
            ++solverPerf.nIterations() < maxIter_
         && !solverPerf.checkConvergence(tolerance_, relTol_)
        )
     || solverPerf.nIterations() < minIter_
    );

    matrix().setResidualField
    (
        ConstPrecisionAdaptor<scalar, solveScalar>(rA)(),
        fieldName_,
        false
    );

    return solverPerf;
}
