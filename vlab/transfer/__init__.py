"""The transfer system: plants behind one protocol (command, advance, measure)."""

from vlab.transfer.plants import IdealPlant, LinearPhysicalSubstructure, NoPlant, physical_chain
from vlab.transfer.registry import PLANTS

__all__ = ["PLANTS", "IdealPlant", "LinearPhysicalSubstructure", "NoPlant", "physical_chain"]
