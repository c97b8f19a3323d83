"""Procedural unseen objects (tools and distractors) with their true functional regions."""
