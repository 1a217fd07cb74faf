piezoshell_manifest: 1
stage: reduce
case: synthetic
tool: {version: 0.1.0, build_id: synthetic-generate-py}
inputs:
  build_id: synthetic-generate-py
  sections: {}
  overrides: []
  files: {generate.py: "802e2af2b8411abb"}
  upstream: {}
files:
  A.mtx: {xxh3: "fbbef835d54195f6", bytes: 303}
  B.mtx: {xxh3: "b8a4d03febeceefd", bytes: 456}
  C.mtx: {xxh3: "8c1d412eee316a8b", bytes: 226}
  Cm.mtx: {xxh3: "51a6d5f6a504b312", bytes: 255}
  D.mtx: {xxh3: "d52abc8cccdfd08c", bytes: 177}
  E.mtx: {xxh3: "6ada1988b6fbf3a6", bytes: 140}
  F.mtx: {xxh3: "fa95e55045792c0e", bytes: 117}
  freq_hz.mtx: {xxh3: "5507728585367def", bytes: 150}
  truth/A.mtx: {xxh3: "ab8e07ccf7044347", bytes: 4042}
  truth/B.mtx: {xxh3: "308512419098f536", bytes: 2402}
  truth/C.mtx: {xxh3: "a6de766ec5395b11", bytes: 1835}
  truth/Cm.mtx: {xxh3: "65a67741221a6ed1", bytes: 1163}
  truth/D.mtx: {xxh3: "7a659838cf71e0ea", bytes: 948}
  truth/E.mtx: {xxh3: "493524068356f886", bytes: 453}
  truth/F.mtx: {xxh3: "2a40bc3e03e5725d", bytes: 245}
  truth/freq_hz.mtx: {xxh3: "979fa7a7eedd3f35", bytes: 432}
data:
  nx: 6
  modes: 3
  freq_hz: [9.573, 23.333, 31.439]
  zeta: [0.01, 0.01, 0.01]
  inputs: {u1: "A1L [V]", u2: "A2L [V]", u3: "A3L [V]", u4: "A1R [V]", u5: "A2R [V]", u6: "A3R [V]"}
  disturbances: {w1: "shaker [N]"}
  outputs: {y1: "S1L [V]", y2: "S2L [V]", y3: "S3L [V]", y4: "S1R [V]", y5: "S2R [V]", y6: "S3R [V]"}
  measurements: {m1: "P1 [m]", m2: "P2 [m]", m3: "P3 [m]"}
  truth: {nx: 40, modes: 20, freq_hz: [9.573, 23.333, 31.439, 37.8, 42.6, 48.9, 55.1, 61.7, 69.4, 76.2, 84.8, 93.5, 103.1, 113.6, 124.9, 136.2, 149.5, 163.0, 177.4, 192.8], static_correction: true}
