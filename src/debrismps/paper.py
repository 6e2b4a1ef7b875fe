"""The numbers of Abe, Fujinami & Funaki's flume (``../shared/paper/PAPER.md``) that the
reproduction, its findings and the sweeps measure at: one home, imported everywhere else."""

STATION = 1.2  # m down the flume, the station of the paper's Figure 3
PROFILE_TIME = 2.0  # s, the time of Figure 3 (about uniform flow)
FRONT_TIMES = (0.5, 1.0, 1.5)  # s, the times the text of Figure 2 names
PLANVIEW_TIMES = (0.5, 1.0, 1.5, 2.0)  # s, the panels of Figure 2
FLUME_LENGTH = 2.0  # m, the length shown in Figure 2
