"""The augmentation service: planar tool-augmentation problems answered over the bus."""
