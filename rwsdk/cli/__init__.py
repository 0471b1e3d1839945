"""The ``rwsdk`` command line."""
