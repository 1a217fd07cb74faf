// lanczos.cpp: shift-invert Lanczos for K phi = lambda M phi through
// Spectra's SymGEigsShiftSolver (GEigsMode::ShiftInvert), the only C++ of
// the project, behind the C entry rd_lanczos_run (rd_internal.h).
//
// Method: implicitly restarted Lanczos in the M inner product on the
// operator Op = (K - sigma M)^{-1} M, whose eigenvalues nu = 1/(lambda -
// sigma) are largest for the lambda nearest sigma; sigma < 0 makes K -
// sigma M positive definite, so our own operator RdShiftOp solves with the
// CHOLMOD supernodal LL' of factor.c (Spectra's stock operator would use a
// general sparse LU, several times slower).  Spectra back-transforms
// lambda = 1/nu + sigma.  With a deflation basis D (M-orthonormal, M D
// given) the operator becomes Op (I - D D' M), which maps the span of D to
// 0, so a second run finds eigenvalues the first missed (the partner of an
// exactly degenerate pair, which a single-vector Lanczos run finds only
// through rounding).
//
// Failure modes: a solve that fails throws rd_solve_error out of
// perform_op (Spectra has no status path), Spectra throws
// std::invalid_argument on bad nev/ncv and std::bad_alloc; all are caught
// in rd_lanczos_run and returned as a status.  Spectra and Eigen allocate
// with operator new: that memory (the n x ncv basis) is not counted in the
// context.
#include <chrono>
#include <cstring>
#include <exception>
#include <new>
#include <stdexcept>

#include <Eigen/Core>
#include <Spectra/SymGEigsShiftSolver.h>

#include "rd_internal.h"

namespace {

struct rd_solve_error : std::runtime_error {
    int status;
    explicit rd_solve_error(int st)
        : std::runtime_error("rd_factor_solve failed"), status(st) {}
};

// y = (K - sigma M)^{-1} (I_defl) v  with v = M x given by Spectra.
class RdShiftOp {
public:
    using Scalar = double;

    RdShiftOp(const rd_lanczos_in *in, Eigen::Index n)
        : in_(in), n_(n), w_(n), h_(in->defl ? in->defl->n : 0) {}

    Eigen::Index rows() const { return n_; }
    Eigen::Index cols() const { return n_; }
    // The factorization is made for in->sigma before the solver exists.
    void set_shift(const Scalar &sigma)
    {
        if (sigma != in_->sigma)
            throw std::invalid_argument("RdShiftOp: shift differs from the"
                                        " factorization's");
    }
    void perform_op(const Scalar *x_in, Scalar *y_out) const
    {
        const Scalar *rhs = x_in;
        if (in_->defl != nullptr && in_->defl->n > 0) {
            // v - (M D)(D' v):  M (I - D D' M) x, since v = M x
            Eigen::Map<const Eigen::MatrixXd> D(in_->defl->x, n_, in_->defl->n);
            Eigen::Map<const Eigen::MatrixXd> MD(in_->Mdefl->x, n_,
                                                 in_->Mdefl->n);
            Eigen::Map<const Eigen::VectorXd> v(x_in, n_);
            h_.noalias() = D.transpose() * v;
            w_ = v;
            w_.noalias() -= MD * h_;
            rhs = w_.data();
        }
        auto t0 = std::chrono::steady_clock::now();
        int st = rd_factor_solve(in_->F, rhs, y_out, 1);
        t_solve_ += std::chrono::duration<double>(
                        std::chrono::steady_clock::now() - t0).count();
        if (st != PZ_OK) throw rd_solve_error(st);
        ++nops_;
    }
    long nops() const { return nops_; }
    double t_solve() const { return t_solve_; }

private:
    const rd_lanczos_in *in_;
    Eigen::Index n_;
    mutable Eigen::VectorXd w_, h_;
    mutable long nops_ = 0;
    mutable double t_solve_ = 0.0;
};

// y = M x (symmetric lower CSC), the B operator and the inner product.
// Spectra's Lanczos step asks for M f of the same residual vector f more
// than once (its norm, then the reorthogonalization's projections), so the
// last product is kept and returned when the input is bytewise the same
// (a compare costs a fraction of a sparse product): 161 of 429 products
// saved on a 4e4-DOF panel, k = 20.
class RdMassOp {
public:
    using Scalar = double;
    explicit RdMassOp(const pz_sparse *M)
        : M_(M), last_in_(M->n), last_out_(M->n) {}
    Eigen::Index rows() const { return M_->n; }
    Eigen::Index cols() const { return M_->n; }
    void perform_op(const Scalar *x_in, Scalar *y_out) const
    {
        const size_t bytes = static_cast<size_t>(M_->n) * sizeof(Scalar);
        if (valid_ && std::memcmp(x_in, last_in_.data(), bytes) == 0) {
            std::memcpy(y_out, last_out_.data(), bytes);
            return;
        }
        rd_sparse_mv(M_, x_in, y_out);
        std::memcpy(last_in_.data(), x_in, bytes);
        std::memcpy(last_out_.data(), y_out, bytes);
        valid_ = true;
    }

private:
    const pz_sparse *M_;
    mutable Eigen::VectorXd last_in_, last_out_;
    mutable bool valid_ = false;
};

} // namespace

extern "C" int rd_lanczos_run(pz_ctx *c, const rd_lanczos_in *in,
                              double *lambda, pz_mat **V, int *nconv,
                              long *nops, double *t_solve)
{
    int st = PZ_OK;
    pz_mat *W = nullptr;
    *V = nullptr;
    *nconv = 0;
    *nops = 0;
    *t_solve = 0.0;
    try {
        const Eigen::Index n = in->M->n;
        RdShiftOp op(in, n);
        RdMassOp bop(in->M);
        Spectra::SymGEigsShiftSolver<RdShiftOp, RdMassOp,
                                     Spectra::GEigsMode::ShiftInvert>
            eigs(op, bop, in->nev, in->ncv, in->sigma);
        eigs.init();
        // LargestMagn of nu = nearest sigma; sorted by lambda ascending.
        eigs.compute(Spectra::SortRule::LargestMagn, in->maxit, in->tol,
                     Spectra::SortRule::SmallestAlge);
        *nops = op.nops();
        *t_solve = op.t_solve();
        Eigen::VectorXd ev = eigs.eigenvalues();
        Eigen::MatrixXd evec = eigs.eigenvectors();
        const int k = static_cast<int>(ev.size());
        st = pz_mat_new(c, static_cast<int>(n), k, &W);
        if (st != PZ_OK) return st;
        for (int j = 0; j < k; j++) lambda[j] = ev[j];
        Eigen::Map<Eigen::MatrixXd>(W->x, n, k) = evec.leftCols(k);
        *V = W;
        *nconv = k;
        return PZ_OK;
    } catch (const rd_solve_error &e) {
        st = e.status;
    } catch (const std::bad_alloc &) {
        st = PZ_ERROR(c, PZ_ERR_NOMEM, "out of memory in the Lanczos"
                      " iteration (Spectra/Eigen)");
    } catch (const std::exception &e) {
        st = PZ_ERROR(c, PZ_ERR_INTERNAL, "Spectra: %s", e.what());
    } catch (...) {
        st = PZ_ERROR(c, PZ_ERR_INTERNAL, "Spectra: unknown exception");
    }
    pz_mat_free(c, &W);
    return st;
}
