; Pigeons into holes, one pigeon a hole: with one hole fewer than pigeons the problem has no
; plan, but relaxed reachability sees every goal as reachable, so only exhausting the search
; proves it. A search that takes far longer than any test waits: for limits and cancellation.
(define (domain holes)
  (:requirements :typing :durative-actions)
  (:types pigeon hole)
  (:predicates (free ?h - hole) (out ?p - pigeon) (placed ?p - pigeon))
  (:durative-action place
    :parameters (?p - pigeon ?h - hole)
    :duration (= ?duration 1)
    :condition (and (at start (out ?p)) (at start (free ?h)))
    :effect (and (at start (not (out ?p))) (at start (not (free ?h))) (at end (placed ?p)))))
