"""toolcog.augmentation."""
