name: smoke
description: >
  Two small domains, full PSALM-V loop, one seed each: checks that the service, its workers
  and the evaluation client work end to end (a couple of minutes on two cores).
root: ../../..
proposer: symbolic
budget: {max_iterations: 30, max_steps: 300, planner_timeout_s: 10, max_wall_s: 300}
repeat: 1
entries:
  - name: blocksworld
    env: pddl
    options:
      domain_file: benchmarks/pddl/blocksworld/domain.pddl
      problem_file: benchmarks/pddl/blocksworld/p01.pddl
  - name: gripper
    env: pddl
    options:
      domain_file: benchmarks/pddl/gripper/domain.pddl
      problem_file: benchmarks/pddl/gripper/p01.pddl
