;; The ALFRED planning domain (askforalfred/alfred, gen/planner/domains/PutTaskExtended_domain.pddl)
;; reduced to the PSALM-V paper's ten actions. What changed, and why:
;; - PickupObjectInReceptacle1/PickupObjectNoReceptacle -> PickupObject, PutObjectInReceptacle1 ->
;;   PutObject: every object here lies in some receptacle; receptacle objects (a mug holding a
;;   spoon) are left out, and with them PutObjectInReceptacleObject1 / PutReceptacleObject...
;; - (not (holdsAny ?a)) is written as the positive (handEmpty ?a), and the forall over every
;;   receptacle in GotoLocation / OpenObject is reduced to the receptacle acted on: quantified
;;   preconditions are outside what the learner can propose, and the meaning is kept.
;; - PickupObject names the receptacle (?r): ALFRED's forall-delete of inReceptacle becomes a
;;   delete on ?r, and (receptacleAtLocation ?r ?l), implied in ALFRED, is written out.
;; - Pickup and Put need an openable receptacle open, as AI2-THOR does (ALFRED's planning
;;   domain leaves it out; here an object put into a closed fridge could not be seen to be there).
;; - Clean/Heat/Cool/Slice need the object's cleanable/heatable/coolable/sliceable property and
;;   not to be clean/hot/cool/sliced already (repeating them changes nothing, as in ALFRED).
;; - No action costs (the learner induces no numeric effects). ALFRED's type `object` is PDDL's root
;;   type (every term would be one), so objects that can be picked up are of type `item`.
(define (domain alfred-household)
  (:requirements :typing :negative-preconditions :disjunctive-preconditions
                 :conditional-effects)
  (:types agent location receptacle item rtype otype)
  (:constants sinkbasintype microwavetype fridgetype - rtype knifetype - otype)
  (:predicates
    (atLocation ?a - agent ?l - location)
    (receptacleAtLocation ?r - receptacle ?l - location)
    (objectAtLocation ?o - item ?l - location)
    (openable ?r - receptacle)
    (opened ?r - receptacle)
    (inReceptacle ?o - item ?r - receptacle)
    (receptacleType ?r - receptacle ?t - rtype)
    (objectType ?o - item ?t - otype)
    (holds ?a - agent ?o - item)
    (handEmpty ?a - agent)
    (isClean ?o - item)
    (cleanable ?o - item)
    (isHot ?o - item)
    (heatable ?o - item)
    (isCool ?o - item)
    (coolable ?o - item)
    (toggleable ?o - item)
    (isOn ?o - item)
    (isToggled ?o - item)
    (sliceable ?o - item)
    (isSliced ?o - item))

  (:action GotoLocation
    :parameters (?a - agent ?lStart - location ?lEnd - location)
    :precondition (atLocation ?a ?lStart)
    :effect (and (atLocation ?a ?lEnd) (not (atLocation ?a ?lStart))))

  (:action OpenObject
    :parameters (?a - agent ?l - location ?r - receptacle)
    :precondition (and (atLocation ?a ?l) (receptacleAtLocation ?r ?l) (openable ?r)
                       (not (opened ?r)))
    :effect (opened ?r))

  (:action CloseObject
    :parameters (?a - agent ?l - location ?r - receptacle)
    :precondition (and (atLocation ?a ?l) (receptacleAtLocation ?r ?l) (openable ?r) (opened ?r))
    :effect (not (opened ?r)))

  (:action PickupObject
    :parameters (?a - agent ?l - location ?o - item ?r - receptacle)
    :precondition (and (atLocation ?a ?l) (objectAtLocation ?o ?l) (inReceptacle ?o ?r)
                       (receptacleAtLocation ?r ?l) (handEmpty ?a)
                       (or (not (openable ?r)) (opened ?r)))
    :effect (and (not (inReceptacle ?o ?r)) (not (objectAtLocation ?o ?l)) (holds ?a ?o)
                 (not (handEmpty ?a))))

  (:action PutObject
    :parameters (?a - agent ?l - location ?o - item ?r - receptacle)
    :precondition (and (atLocation ?a ?l) (receptacleAtLocation ?r ?l) (holds ?a ?o)
                       (or (not (openable ?r)) (opened ?r)))
    :effect (and (inReceptacle ?o ?r) (objectAtLocation ?o ?l) (not (holds ?a ?o))
                 (handEmpty ?a)))

  (:action CleanObject
    :parameters (?a - agent ?l - location ?r - receptacle ?o - item)
    :precondition (and (receptacleType ?r sinkbasintype) (atLocation ?a ?l)
                       (receptacleAtLocation ?r ?l) (holds ?a ?o) (cleanable ?o)
                       (not (isClean ?o)))
    :effect (isClean ?o))

  (:action HeatObject
    :parameters (?a - agent ?l - location ?r - receptacle ?o - item)
    :precondition (and (receptacleType ?r microwavetype) (atLocation ?a ?l)
                       (receptacleAtLocation ?r ?l) (holds ?a ?o) (heatable ?o)
                       (not (isHot ?o)))
    :effect (isHot ?o))

  (:action CoolObject
    :parameters (?a - agent ?l - location ?r - receptacle ?o - item)
    :precondition (and (receptacleType ?r fridgetype) (atLocation ?a ?l)
                       (receptacleAtLocation ?r ?l) (holds ?a ?o) (coolable ?o)
                       (not (isCool ?o)))
    :effect (isCool ?o))

  (:action ToggleObject
    :parameters (?a - agent ?l - location ?o - item)
    :precondition (and (atLocation ?a ?l) (objectAtLocation ?o ?l) (toggleable ?o))
    :effect (and (when (isOn ?o) (not (isOn ?o)))
                 (when (not (isOn ?o)) (isOn ?o))
                 (isToggled ?o)))

  (:action SliceObject
    :parameters (?a - agent ?l - location ?co - item ?ko - item)
    :precondition (and (objectType ?ko knifetype) (atLocation ?a ?l) (objectAtLocation ?co ?l)
                       (sliceable ?co) (holds ?a ?ko) (not (isSliced ?co)))
    :effect (isSliced ?co)))
