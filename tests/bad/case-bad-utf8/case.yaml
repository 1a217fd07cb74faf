name: tiny
description: Prüfstand
