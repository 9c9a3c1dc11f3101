; Ten pigeons, nine holes: no plan.
(define (problem holes-10) (:domain holes)
  (:objects p0 p1 p2 p3 p4 p5 p6 p7 p8 p9 - pigeon h0 h1 h2 h3 h4 h5 h6 h7 h8 - hole)
  (:init (out p0) (out p1) (out p2) (out p3) (out p4) (out p5) (out p6) (out p7) (out p8) (out p9) (free h0) (free h1) (free h2) (free h3) (free h4) (free h5) (free h6) (free h7) (free h8))
  (:goal (and (placed p0) (placed p1) (placed p2) (placed p3) (placed p4) (placed p5) (placed p6) (placed p7) (placed p8) (placed p9))))
