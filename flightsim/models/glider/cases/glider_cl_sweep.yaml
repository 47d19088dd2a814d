# The command `flightsim glider --sweep-cl START:STOP:STEP` runs this scenario with its sweep.
name: glider_cl_sweep
model: glider
description: CL sweep of the glider from the 2000 ft mountain top.
