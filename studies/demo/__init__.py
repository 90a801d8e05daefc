"""The demo study ofai-tube: its bundle folder and the demo accounts."""
