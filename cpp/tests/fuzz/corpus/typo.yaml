modle:
  preset: paper
