; Only the type declared twice (the domain's): yutu2 is declared once, as a rover.
(define (problem lenient-p01)
  (:domain lenient)
  (:objects yutu2 - rover s1 s2 - place)
  (:init (at yutu2 s1) (awake yutu2) (link s1 s2))
  (:goal (and (at yutu2 s2) (reported yutu2 s2))))
