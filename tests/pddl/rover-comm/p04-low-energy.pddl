; Energy 79 is below the move threshold of 80: the rover cannot leave s1.
(define (problem rover-comm-p04)
  (:domain rover-comm)
  (:objects yutu2 - rover s1 s2 - location)
  (:init
    (at yutu2 s1)
    (reachable s1 s2)
    (= (energy yutu2) 79)
    (= (distance s1 s2) 10))
  (:goal (at yutu2 s2)))
