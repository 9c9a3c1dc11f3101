; What VAL reads and a strict reader refuses: the type `rover` is declared twice, once
; under `vehicle` and once under `agent` (VAL: a subtype of both). The actions need a
; vehicle (`drive`) and an agent (`report`), so a plan that uses one rover in both roles is
; valid only if both parents hold.
(define (domain lenient)
  (:requirements :typing :durative-actions)
  (:types vehicle agent place - object
          rover - vehicle
          rover - agent)
  (:predicates (at ?v - vehicle ?p - place)
               (link ?from ?to - place)
               (awake ?a - agent)
               (reported ?a - agent ?p - place))
  (:durative-action drive
    :parameters (?v - vehicle ?from ?to - place)
    :duration (= ?duration 10)
    :condition (and (at start (at ?v ?from)) (over all (link ?from ?to)))
    :effect (and (at start (not (at ?v ?from))) (at end (at ?v ?to))))
  (:durative-action report
    :parameters (?a - agent ?p - place)
    :duration (= ?duration 5)
    :condition (over all (awake ?a))
    :effect (at end (reported ?a ?p))))
