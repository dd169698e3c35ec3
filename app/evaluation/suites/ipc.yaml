name: ipc
description: >
  Every domain in benchmarks/pddl (30 IPC and classical domains), problem p01, one
  seed, full loop, symbolic proposer, with a modest budget (50 iterations, 500 executed
  actions, 10 s per planner call, 150 s of loop time per job) so the whole suite finishes
  in reasonable time on two shared cores.
root: ../../..
proposer: symbolic
budget: {max_iterations: 50, max_steps: 500, planner_timeout_s: 10, max_wall_s: 150}
repeat: 1
entries:
  - name: alfred
    env: pddl
    options:
      domain_file: benchmarks/pddl/alfred/domain.pddl
      problem_file: benchmarks/pddl/alfred/p01.pddl
  - name: barman
    env: pddl
    options:
      domain_file: benchmarks/pddl/barman/domain.pddl
      problem_file: benchmarks/pddl/barman/p01.pddl
  - name: blocksworld
    env: pddl
    options:
      domain_file: benchmarks/pddl/blocksworld/domain.pddl
      problem_file: benchmarks/pddl/blocksworld/p01.pddl
  - name: briefcaseworld
    env: pddl
    options:
      domain_file: benchmarks/pddl/briefcaseworld/domain.pddl
      problem_file: benchmarks/pddl/briefcaseworld/p01.pddl
  - name: childsnack
    env: pddl
    options:
      domain_file: benchmarks/pddl/childsnack/domain.pddl
      problem_file: benchmarks/pddl/childsnack/p01.pddl
  - name: depots
    env: pddl
    options:
      domain_file: benchmarks/pddl/depots/domain.pddl
      problem_file: benchmarks/pddl/depots/p01.pddl
  - name: driverlog
    env: pddl
    options:
      domain_file: benchmarks/pddl/driverlog/domain.pddl
      problem_file: benchmarks/pddl/driverlog/p01.pddl
  - name: elevators
    env: pddl
    options:
      domain_file: benchmarks/pddl/elevators/domain.pddl
      problem_file: benchmarks/pddl/elevators/p01.pddl
  - name: ferry
    env: pddl
    options:
      domain_file: benchmarks/pddl/ferry/domain.pddl
      problem_file: benchmarks/pddl/ferry/p01.pddl
  - name: floortile
    env: pddl
    options:
      domain_file: benchmarks/pddl/floortile/domain.pddl
      problem_file: benchmarks/pddl/floortile/p01.pddl
  - name: grid
    env: pddl
    options:
      domain_file: benchmarks/pddl/grid/domain.pddl
      problem_file: benchmarks/pddl/grid/p01.pddl
  - name: gripper
    env: pddl
    options:
      domain_file: benchmarks/pddl/gripper/domain.pddl
      problem_file: benchmarks/pddl/gripper/p01.pddl
  - name: hanoi
    env: pddl
    options:
      domain_file: benchmarks/pddl/hanoi/domain.pddl
      problem_file: benchmarks/pddl/hanoi/p01.pddl
  - name: logistics
    env: pddl
    options:
      domain_file: benchmarks/pddl/logistics/domain.pddl
      problem_file: benchmarks/pddl/logistics/p01.pddl
  - name: miconic
    env: pddl
    options:
      domain_file: benchmarks/pddl/miconic/domain.pddl
      problem_file: benchmarks/pddl/miconic/p01.pddl
  - name: miconic-fulladl
    env: pddl
    options:
      domain_file: benchmarks/pddl/miconic-fulladl/domain.pddl
      problem_file: benchmarks/pddl/miconic-fulladl/p01.pddl
  - name: miconic-simpleadl
    env: pddl
    options:
      domain_file: benchmarks/pddl/miconic-simpleadl/domain.pddl
      problem_file: benchmarks/pddl/miconic-simpleadl/p01.pddl
  - name: newspapers
    env: pddl
    options:
      domain_file: benchmarks/pddl/newspapers/domain.pddl
      problem_file: benchmarks/pddl/newspapers/p01.pddl
  - name: nomystery
    env: pddl
    options:
      domain_file: benchmarks/pddl/nomystery/domain.pddl
      problem_file: benchmarks/pddl/nomystery/p01.pddl
  - name: npuzzle
    env: pddl
    options:
      domain_file: benchmarks/pddl/npuzzle/domain.pddl
      problem_file: benchmarks/pddl/npuzzle/p01.pddl
  - name: parking
    env: pddl
    options:
      domain_file: benchmarks/pddl/parking/domain.pddl
      problem_file: benchmarks/pddl/parking/p01.pddl
  - name: rovers
    env: pddl
    options:
      domain_file: benchmarks/pddl/rovers/domain.pddl
      problem_file: benchmarks/pddl/rovers/p01.pddl
  - name: satellite
    env: pddl
    options:
      domain_file: benchmarks/pddl/satellite/domain.pddl
      problem_file: benchmarks/pddl/satellite/p01.pddl
  - name: schedule
    env: pddl
    options:
      domain_file: benchmarks/pddl/schedule/domain.pddl
      problem_file: benchmarks/pddl/schedule/p01.pddl
  - name: sokoban
    env: pddl
    options:
      domain_file: benchmarks/pddl/sokoban/domain.pddl
      problem_file: benchmarks/pddl/sokoban/p01.pddl
  - name: storage
    env: pddl
    options:
      domain_file: benchmarks/pddl/storage/domain.pddl
      problem_file: benchmarks/pddl/storage/p01.pddl
  - name: tpp
    env: pddl
    options:
      domain_file: benchmarks/pddl/tpp/domain.pddl
      problem_file: benchmarks/pddl/tpp/p01.pddl
  - name: tyreworld
    env: pddl
    options:
      domain_file: benchmarks/pddl/tyreworld/domain.pddl
      problem_file: benchmarks/pddl/tyreworld/p01.pddl
  - name: visitall
    env: pddl
    options:
      domain_file: benchmarks/pddl/visitall/domain.pddl
      problem_file: benchmarks/pddl/visitall/p01.pddl
  - name: zenotravel
    env: pddl
    options:
      domain_file: benchmarks/pddl/zenotravel/domain.pddl
      problem_file: benchmarks/pddl/zenotravel/p01.pddl
