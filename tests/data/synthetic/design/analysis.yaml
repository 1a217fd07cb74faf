# synthetic design: closed-loop analysis (scipy oracle)
# residual: ||P - rhs(P)||_F / ||P||_F of the DARE; cond: 2-norm condition
# attenuation: |T_wy(e^{j w T})| (plant + controller) vs open-loop |G_wy|, V/N
source: "tests/data/synthetic/generate.py, scipy 1.17.1, numpy 2.4.6"
lq: {residual: 3.74789545849444e-12, cond: 4557893142.683961, norm_fro: 947950193509.4934, asymmetry: 0.0, min_eig: 173.95879489041386, spectral_radius: 0.9986557870225253, sda: {iterations: 15, residual: 5.010208114505663e-13, P_agreement: 7.516891824884487e-10, L_agreement: 1.4910834408331053e-09}}
kalman: {residual: 4.458736424358174e-12, cond: 409376.5290045924, spectral_radius: 0.9952034348832768}
closed_loop: {spectral_radius: 0.998655787022596, controller_spectral_radius: 1.0, separation_error: 7.167690494844204e-13}
internal_model: {max_radius_error: 1.1102230246251565e-16, max_tone_error: 2.7755575615628914e-17}
attenuation: [{freq_hz: 9.573, open_loop: 0.6218007314563732, closed_loop: 1.6940658945086007e-21, ratio: 2.7244514340483047e-21}, {freq_hz: 23.333, open_loop: 0.05638230566122267, closed_loop: 2.7939250479261703e-20, ratio: 4.95532244586392e-19}, {freq_hz: 31.439, open_loop: 0.026646279070993283, closed_loop: 2.7939250479261703e-20, ratio: 1.0485235257359414e-18}]
