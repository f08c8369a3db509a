"""The Workshop: write and repair the DQN's own functions, checked in three levels.

- `model`: the exercise schema and the loader of content/workshop/*.toml;
- `source`: the starting file and the reference, both made from the live dqn source;
- `families/`: per real function, its behaviour cases and how to plug a learner's version in;
- `level1` (behaviour), `probes` (level 2: tiny MDPs with known Q-values), `cartpole` (level 3);
- `child`: the process that runs a learner's file; `runner`: starts it with time and memory
  limits and streams its results; `files` and `progress`: the learner's files and progress in
  the data folder; `validate`: what `palace check` asks of every exercise.

The learner's code only ever runs in `child`, a separate process: never in the app's.
"""
