"""FASTSim 3.1.0's Prius (2016_TOYOTA_Prius_Two) over UDDS, as `bondcell
bench` times it: the import, the loading and one run in this process.
Prints one line: the seconds of the run alone (`SimDrive.walk`), and the
distance driven (m) so that a run that did nothing is caught.
"""
import time

import fastsim as fsim

veh = fsim.Vehicle.from_resource("2016_TOYOTA_Prius_Two.yaml")
cyc = fsim.Cycle.from_resource("udds.csv")
sd = fsim.SimDrive(veh, cyc)
t0 = time.perf_counter()
sd.walk()
took = time.perf_counter() - t0
dist = sd.to_dict()["veh"]["state"]["dist_meters"]
print(f"{took!r},{dist!r}")
