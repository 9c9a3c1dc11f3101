; s3 has no way in: the goal cannot be reached.
(define (problem rover-comm-p03)
  (:domain rover-comm)
  (:objects yutu2 - rover s1 s2 s3 - location)
  (:init
    (at yutu2 s1)
    (reachable s1 s2)
    (= (energy yutu2) 100)
    (= (distance s1 s2) 10)
    (= (distance s2 s3) 10))
  (:goal (at yutu2 s3)))
