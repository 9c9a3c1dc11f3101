; rover-comm p01 with the initial energy given twice (IPC 2006 pathways does this).
(define (problem rover-comm-energy-twice)
  (:domain rover-comm)
  (:objects yutu2 - rover s1 s2 - location)
  (:init
    (at yutu2 s1)
    (reachable s1 s2)
    (= (energy yutu2) 50)
    ; given again: VAL (and hpom) keep the last value, so the move (energy >= 80) can start
    (= (energy yutu2) 100)
    (= (distance s1 s2) 10)
    ; the window [66, 188] s: open at 66, closed from 189 (SPEC §3)
    (at 66 (communication_accessible))
    (at 189 (not (communication_accessible))))
  (:goal (and (at yutu2 s2) (done_downlink yutu2)))
  (:metric minimize (total-time)))
