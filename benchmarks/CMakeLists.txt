# benchmark programs are added per solver
