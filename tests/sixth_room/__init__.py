"""A sixth room for tests/test_rooms_from_data.py: its demos and its predictions, as a room of
the palace keeps them (palace/demos/<room>.py, palace/predictions/<room>.py), in a test package."""
