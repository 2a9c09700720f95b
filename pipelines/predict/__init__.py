"""The predict stage: the config's robot at each row of a data file (its actuators' values
and the tip load), solved by the loading protocol; the markers' predicted positions."""
