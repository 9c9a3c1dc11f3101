; The first window [66, 80] s is shorter than the shortest downlink (20 s), so the
; downlink must wait for the second window [200, 300] s.
(define (problem rover-comm-p02)
  (:domain rover-comm)
  (:objects yutu2 - rover s1 s2 - location)
  (:init
    (at yutu2 s1)
    (reachable s1 s2)
    (= (energy yutu2) 100)
    (= (distance s1 s2) 10)
    (at 66 (communication_accessible))
    (at 81 (not (communication_accessible)))
    (at 200 (communication_accessible))
    (at 301 (not (communication_accessible))))
  (:goal (and (at yutu2 s2) (done_downlink yutu2)))
  (:metric minimize (total-time)))
