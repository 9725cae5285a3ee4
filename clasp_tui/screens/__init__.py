"""The app's screens: chat (main), demonstration capture, schema review, compatibility plot and
skill library."""
