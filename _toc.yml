format: jb-book
root: book/intro
parts:
  - caption: A runnable demonstration
    chapters:
      - file: book/gridworld_demo
  - caption: Back matter
    chapters:
      - file: book/bibliography
