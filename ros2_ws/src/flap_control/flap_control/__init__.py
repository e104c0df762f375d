"""Flight control: angular-rate filter, ESO, SO(3) attitude controllers, trajectory controllers, differential tracker, allocation, reference tasks and their nodes."""
