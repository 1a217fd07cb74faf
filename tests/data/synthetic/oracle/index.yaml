# oracle sets for the design stage (see oracle/README.md)
# each case folder holds the .mtx files listed under files
source: "tests/data/synthetic/generate.py oracle; scipy 1.17.1, numpy 2.4.6, mpmath 1.3.0"
dare: "P = A' P A - A' P B (R + B' P B)^-1 B' P A + Q; K = (R + B' P B)^-1 B' P A"
residual: "||P - rhs(P)||_F / ||P||_F"
cases:
  random1: {kind: random, n: 4, m: 1, files: [A, B, Q, R, P, K], residual: 1.7820318745978816e-15, cond: 69.63425652787245, spectral_radius: 0.5855153943109197, sda_gain_agreement: 2.1728369521541513e-15}
  random2: {kind: random, n: 5, m: 2, files: [A, B, Q, R, P, K], residual: 1.4638741735106903e-15, cond: 17.466895200194333, spectral_radius: 0.4902142868201662, sda_gain_agreement: 5.657359716202441e-16}
  random3: {kind: random, n: 6, m: 3, files: [A, B, Q, R, P, K], residual: 4.164392797336119e-15, cond: 27.028322946393068, spectral_radius: 0.4065201457188406, sda_gain_agreement: 2.571450663002211e-15}
  random4: {kind: random, n: 7, m: 1, files: [A, B, Q, R, P, K], residual: 3.724510341092793e-15, cond: 16.937892523884464, spectral_radius: 0.5604636213527348, sda_gain_agreement: 7.070307160352618e-15}
  random5: {kind: random, n: 8, m: 2, files: [A, B, Q, R, P, K], residual: 3.608139828170999e-14, cond: 157.58597621121606, spectral_radius: 0.6014605600486449, sda_gain_agreement: 7.429162081200257e-15}
  scalar1: {kind: scalar, a: 1.05, b: 0.5, q: 2.0, r: 0.3, p: 2.9394729098152617, k: 1.4912268409766054, a_cl: 0.3043865795116973, scipy_rel_diff: 0.0, files: [A, B, Q, R, P, K]}
  scalar2: {kind: scalar, a: 0.9995, b: 0.01, q: 1.0, r: 10.0, p: 270.58907311376754, k: 0.2697239350813082, a_cl: 0.9968027606491869, scipy_rel_diff: 3.697282231088431e-14, files: [A, B, Q, R, P, K]}
  modal: {kind: modal, freq_hz: [9.5, 60.0], zeta: [0.01, 0.01], T: 0.0001, n: 4, m: 1, files: [A, B, Q, R, P, K], residual: 6.918695825962268e-16, cond: 142179.02668384564, spectral_radius_open: 0.9999403115210102, spectral_radius: 0.9997110565852924, sda_gain_agreement: 8.45558665783718e-12}
  companion: {kind: companion, freq_hz: [9.573, 23.333, 31.439], T: 0.001, n: 12, m: 1, files: [Phi, Gamma, C, delta, Phi_a, Gamma_a, Phi_d, Gamma_d, Q, R, P, L], residual: 3.88095132188257e-05, cond: 9.535766212781581e+17, norm_fro: 1.2862561493194176e+18, spectral_radius: 0.9983177788225363, trace_P: 1.2875396362030853e+18, cost_of_L: 1.287145919592744e+18, cost_lyapunov_residual: 1.5362862818699527e-09, sda: {iterations: 14, residual: 0.0009360650171240207, cost_of_L: 1.2876121088592591e+18, gain_rel_diff: 0.0012207429042925175}, delta_root_error: 1.3605777260681793e-11}
  expm_modal1: {kind: expm, freq_hz: 9.573, zeta: 0.01, t: 0.001, files: [A, expm], scipy_rel_error: 6.000777376022737e-20}
  expm_modal2: {kind: expm, freq_hz: 31.439, zeta: 0.01, t: 0.5, files: [A, expm], scipy_rel_error: 1.6937146115922808e-14}
  expm_vanloan: {kind: expm, freq_hz: [9.573, 60.0], zeta: [0.01, 0.02], t: 0.001, files: [M, expm], scipy_rel_error: 8.060364387270212e-19, scipy_rel_error_gamma: 1.809181439261705e-16}
