// lanczos.cpp: shift-invert Lanczos for K phi = lambda M phi through
// Spectra (the only C++ of the project), behind the C entry rd_lanczos_run
// (rd_internal.h).
//
// Method: with K - sigma M = P' L L' P (CHOLMOD supernodal Cholesky,
// factor.c; sigma < 0 makes it positive definite), the pencil is equivalent
// to the standard symmetric problem
//     C y = theta y,   C = L^{-1} P M P' L^{-T},   theta = 1/(lambda - sigma),
//     phi = P' L^{-T} y
// (M phi = theta (K - sigma M) phi, multiplied by L^{-1} P).  Spectra's
// SymEigsSolver (implicitly restarted Lanczos, Euclidean inner products)
// finds the largest theta, i.e. the lambda nearest sigma.  One application
// of C costs one forward and one backward solve with L (as one solve with
// K - sigma M) and one product with M; the generalized form of Spectra's
// SymGEigsShiftSolver needs about four more products with M per step for
// its M inner products (measured: 268 M products for 73 solves at 4e4
// DOF; at 1e5 DOF, k = 20, Spectra's own time per run fell from 2.2-2.5 s
// to 1.1-1.4 s, the Lanczos run from 6.0-6.8 s to 5.5-6.0 s, paired runs
// on the loaded machine).  Spectra's stock shift-invert operator would factor with a general
// sparse LU instead; ours solves with the Cholesky factor.
// Deflation: with found vectors Phi (M-orthonormal), Q = orth(L^{-1} P M
// Phi) spans their images y, and the operator (I - Q Q') C (I - Q Q') maps
// them to 0, so a second run finds the eigenvalues the first missed (the
// partner of an exactly degenerate pair, which single-vector Lanczos finds
// only through rounding).
//
// Failure modes: a solve that fails throws rd_solve_error out of
// perform_op (Spectra has no status path), Spectra throws
// std::invalid_argument on bad nev/ncv and std::bad_alloc; all are caught
// in rd_lanczos_run and returned as a status.  Spectra and Eigen allocate
// with operator new: that memory (the n x ncv basis, Q) is not counted in
// the context.
#include <chrono>
#include <cstring>
#include <exception>
#include <new>
#include <stdexcept>

#include <Eigen/Core>
#include <Eigen/QR>
#include <Spectra/SymEigsSolver.h>

#include "rd_internal.h"

namespace {

struct rd_solve_error : std::runtime_error {
    int status;
    explicit rd_solve_error(int st)
        : std::runtime_error("rd_factor_solve failed"), status(st) {}
};

using Clock = std::chrono::steady_clock;

// out = (I - Q Q') L^{-1} P M P' L^{-T} (I - Q Q') x   (Q may be empty)
class RdStdOp {
public:
    using Scalar = double;

    RdStdOp(const rd_lanczos_in *in, Eigen::Index n, const Eigen::MatrixXd &Q)
        : in_(in), n_(n), perm_(rd_factor_perm(in->F)), Q_(Q), u_(n), v_(n),
          w_(n), h_(Q.cols()) {}

    Eigen::Index rows() const { return n_; }
    Eigen::Index cols() const { return n_; }

    void perform_op(const Scalar *x_in, Scalar *y_out) const
    {
        const Scalar *x = x_in;
        if (Q_.cols() > 0) {                        // x <- (I - Q Q') x
            Eigen::Map<const Eigen::VectorXd> xv(x_in, n_);
            h_.noalias() = Q_.transpose() * xv;
            w_ = xv;
            w_.noalias() -= Q_ * h_;
            x = w_.data();
        }
        solve(RD_SOLVE_LT, x, u_.data());           // u = L^{-T} x
        if (perm_ != nullptr)                       // v = P' u
            for (Eigen::Index k = 0; k < n_; k++) v_[perm_[k]] = u_[k];
        else
            v_ = u_;
        rd_sparse_mv(in_->M, v_.data(), w_.data()); // w = M v
        if (perm_ != nullptr)                       // u = P w
            for (Eigen::Index k = 0; k < n_; k++) u_[k] = w_[perm_[k]];
        else
            u_ = w_;
        solve(RD_SOLVE_L, u_.data(), y_out);        // y = L^{-1} u
        if (Q_.cols() > 0) {                        // y <- (I - Q Q') y
            Eigen::Map<Eigen::VectorXd> yv(y_out, n_);
            h_.noalias() = Q_.transpose() * yv;
            yv.noalias() -= Q_ * h_;
        }
        ++nops_;
    }
    long nops() const { return nops_; }
    double t_solve() const { return t_solve_; }

private:
    void solve(int sys, const Scalar *b, Scalar *x) const
    {
        auto t0 = Clock::now();
        int st = rd_factor_solve_sys(in_->F, sys, b, x, 1);
        t_solve_ += std::chrono::duration<double>(Clock::now() - t0).count();
        if (st != PZ_OK) throw rd_solve_error(st);
    }

    const rd_lanczos_in *in_;
    Eigen::Index n_;
    const int64_t *perm_;
    const Eigen::MatrixXd &Q_;
    mutable Eigen::VectorXd u_, v_, w_, h_;
    mutable long nops_ = 0;
    mutable double t_solve_ = 0.0;
};

// P x for the columns of X (n x k), in place through a work vector
void rd_permute_cols(const int64_t *perm, Eigen::MatrixXd &X, bool inverse)
{
    if (perm == nullptr) return;
    Eigen::VectorXd t(X.rows());
    for (Eigen::Index j = 0; j < X.cols(); j++) {
        for (Eigen::Index k = 0; k < X.rows(); k++) {
            if (inverse) t[perm[k]] = X(k, j);      // P' x
            else t[k] = X(perm[k], j);              // P x
        }
        X.col(j) = t;
    }
}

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
        const int64_t *perm = rd_factor_perm(in->F);
        Eigen::MatrixXd Q;
        if (in->defl != nullptr && in->defl->n > 0) {
            // Q = orth(L^{-1} P M Phi): the images of the found vectors
            const int k = in->Mdefl->n;
            Eigen::MatrixXd Z =
                Eigen::Map<const Eigen::MatrixXd>(in->Mdefl->x, n, k);
            rd_permute_cols(perm, Z, false);
            Eigen::MatrixXd Y(n, k);
            st = rd_factor_solve_sys(in->F, RD_SOLVE_L, Z.data(), Y.data(), k);
            if (st != PZ_OK) return st;
            Eigen::HouseholderQR<Eigen::MatrixXd> qr(Y);
            Q = qr.householderQ() * Eigen::MatrixXd::Identity(n, k);
        }
        RdStdOp op(in, n, Q);
        Spectra::SymEigsSolver<RdStdOp> eigs(op, in->nev, in->ncv);
        eigs.init();
        // largest theta = lambda nearest sigma; sorted theta descending,
        // i.e. lambda ascending
        eigs.compute(Spectra::SortRule::LargestAlge, in->maxit, in->tol,
                     Spectra::SortRule::LargestAlge);
        *nops = op.nops();
        Eigen::VectorXd theta = eigs.eigenvalues();
        Eigen::MatrixXd Yv = eigs.eigenvectors();
        int k = static_cast<int>(theta.size());
        while (k > 0 && !(theta[k - 1] > 0.0)) k--;  // deflated null space
        Yv.conservativeResize(Eigen::NoChange, k);
        st = pz_mat_new(c, static_cast<int>(n), k, &W);
        if (st != PZ_OK) return st;
        if (k > 0) {
            // phi = P' L^{-T} y (one block solve)
            auto t0 = Clock::now();
            st = rd_factor_solve_sys(in->F, RD_SOLVE_LT, Yv.data(), W->x, k);
            *t_solve = op.t_solve() +
                       std::chrono::duration<double>(Clock::now() - t0).count();
            if (st != PZ_OK) {
                pz_mat_free(c, &W);
                return st;
            }
            Eigen::Map<Eigen::MatrixXd> Phi(W->x, n, k);
            Eigen::MatrixXd T = Phi;
            rd_permute_cols(perm, T, true);
            Phi = T;
        }
        for (int j = 0; j < k; j++)
            lambda[j] = in->sigma + 1.0 / theta[j];   // theta = 1/(lambda - sigma)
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
