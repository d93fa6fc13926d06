format: jb-book
root: book/intro
parts:
  - caption: A runnable demonstration
    chapters:
      - file: book/gridworld_demo
  - caption: Copying actions
    chapters:
      - file: book/behavioural_cloning
      - file: book/dagger
  - caption: Inverse reinforcement learning
    chapters:
      - file: book/irl_ambiguity
      - file: book/apprenticeship
      - file: book/maxent_irl
      - file: book/gail
  - caption: Putting it together
    chapters:
      - file: book/comparison
      - file: book/beyond_gridworld
      - file: book/rl_and_rlhf
      - file: book/pitfalls
  - caption: Back matter
    chapters:
      - file: book/glossary
      - file: book/bibliography
