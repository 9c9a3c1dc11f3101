; rover-comm with a fixed downlink duration (20 s) instead of [20, 40]: LPG-td 1.4
; refuses duration inequalities ("not supported by this version"), so the outside-planner
; tests use this domain with p01.pddl (crates/cli/tests/portfolio.rs).
; A small rover day after SPEC §3: a communication window as a timed literal pair, ordering
; as done_* propositions, energy as a numeric fluent with a threshold.
(define (domain rover-comm)
  (:requirements :typing :durative-actions :fluents :timed-initial-literals)
  (:types rover location)
  (:predicates
    (at ?r - rover ?l - location)
    (reachable ?from ?to - location)
    (communication_accessible)
    (done_perceive ?r - rover)
    (done_downlink ?r - rover))
  (:functions (energy ?r - rover) (distance ?from ?to - location))
  (:durative-action move
    :parameters (?r - rover ?from ?to - location)
    :duration (= ?duration (* 2 (distance ?from ?to)))
    :condition (and (at start (at ?r ?from))
                    (at start (reachable ?from ?to))
                    (at start (>= (energy ?r) 80)))
    :effect (and (at start (not (at ?r ?from)))
                 (at end (at ?r ?to))
                 (at end (decrease (energy ?r) (distance ?from ?to)))))
  (:durative-action perceive
    :parameters (?r - rover ?l - location)
    :duration (= ?duration 30)
    :condition (and (over all (at ?r ?l)) (at start (>= (energy ?r) 10)))
    :effect (and (at end (done_perceive ?r)) (at end (decrease (energy ?r) 5))))
  (:durative-action downlink
    :parameters (?r - rover)
    :duration (= ?duration 20)
    :condition (and (at start (done_perceive ?r))
                    (over all (communication_accessible)))
    :effect (and (at end (done_downlink ?r)))))
