name: paper
description: >
  The paper's evaluation as far as this service can run it today: only the `pddl`
  environment exists, so the paper's robot BlocksWorld becomes the IPC blocksworld domain
  and ALFRED the `alfred` PDDL domain (the household tasks' 13 actions, no AI2-THOR). The
  full loop and the paper's ablations (without prospection, without error prediction,
  without problem-file checking) plus this implementation's hard-evidence switch, three
  seeds each, symbolic proposer (no LLM).
root: ../../..
proposer: symbolic
budget: {max_iterations: 50, max_steps: 500, planner_timeout_s: 10, max_wall_s: 180}
repeat: 3
variants:
  - name: full
  - name: no-prospection
    ablations: {prospection: false}
  - name: no-error-prediction
    ablations: {error_prediction: false}
  - name: no-problem-check
    ablations: {problem_check: false}
  - name: no-hard-evidence
    ablations: {hard_evidence: false}
entries:
  - name: blocksworld
    env: pddl
    options:
      domain_file: benchmarks/pddl/blocksworld/domain.pddl
      problem_file: benchmarks/pddl/blocksworld/p01.pddl
  - name: alfred
    env: pddl
    options:
      domain_file: benchmarks/pddl/alfred/domain.pddl
      problem_file: benchmarks/pddl/alfred/p01.pddl
