; An object listed twice with two types: `lander` is a vehicle and a place (VAL: a member
; of both types). It drives, and yutu2 reports at it.
(define (problem lenient-p02)
  (:domain lenient)
  (:objects yutu2 - rover lander - vehicle s1 - place lander - place)
  (:init (at yutu2 s1) (awake yutu2) (at lander s1) (link s1 lander) (link lander s1))
  (:goal (and (reported yutu2 lander) (at lander lander))))
